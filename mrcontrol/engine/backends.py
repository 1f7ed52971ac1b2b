"""The numpy and JAX engines: the same functions, looped in Python or compiled.

Both run a :class:`Problem` (a system graph, a time grid, initial states,
parameters and sampled external inputs, all numpy) and return the sampled
outputs. Both step with the problem's scheme, a Butcher tableau of
:mod:`mrcontrol.engine.solvers` (RK4 by default). The JAX engine traces the
right-hand side of :mod:`mrcontrol.engine.core` once per system *structure*
(the graph's key) and scheme into one ``jax.jit``-compiled ``lax.scan`` over
output intervals, each a ``lax.scan`` over its sub-steps. Parameters, inputs and initial states
are arguments of the compiled function, so a new gain, mass or road reuses
it; JAX compiles again only for new array shapes (another batch size or
duration). It computes in float64 inside ``jax.enable_x64(True)``, without
touching the user's global JAX configuration.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

import numpy as np

from .core import make_functions, rk_step, rosenbrock_scheme
from .solvers import RK4

__all__ = ["Problem", "ENGINES", "available_engines", "run_numpy", "run_jax", "jax_function",
           "is_warm"]

#: Engines of :func:`mrcontrol.simulate` and :func:`mrcontrol.simulate_batch`.
ENGINES = ("python-control", "numpy", "jax")


def available_engines():
    """The engines that can run here (``"jax"`` only where JAX is installed)."""
    has_jax = importlib.util.find_spec("jax") is not None
    return tuple(e for e in ENGINES if e != "jax" or has_jax)


@dataclass
class Problem:
    """A batch of scenarios ready to integrate (numpy arrays throughout).

    Attributes
    ----------
    graph : SystemGraph
    grid : TimeGrid
    x0 : numpy.ndarray, shape (n_states, N)
    params : dict
        Every parameter key: a float or an array of shape ``(N,)``.
    stage_inputs : numpy.ndarray, shape (n_intervals, m, n_nodes, n_inputs, R)
        The inputs at the solver's nodes of every sub-step.
    sample_inputs : numpy.ndarray, shape (n_samples, n_inputs, R)
        ``R`` is 1 (shared inputs) or ``N``.
    rows : tuple of int
        System outputs to record.
    return_x : bool
        Also record the states.
    sample_flags : numpy.ndarray of bool, shape (n_intervals, m, n_sampled)
        Sub-steps that end on a sample instant of each sampled leaf
        (:func:`mrcontrol.engine.core.sample_flags`).
    solver : ButcherTableau
        The fixed-step scheme (:mod:`mrcontrol.engine.solvers`), RK4 by default.
    """

    graph: object
    grid: object
    x0: np.ndarray
    params: dict
    stage_inputs: np.ndarray
    sample_inputs: np.ndarray
    rows: tuple
    return_x: bool = False
    sample_flags: np.ndarray = None
    solver: object = RK4

    def __post_init__(self):
        if self.sample_flags is None:
            self.sample_flags = np.zeros(self.grid.shape + (0,), dtype=bool)

    @property
    def size(self):
        """Number of scenarios ``N``."""
        return self.x0.shape[1]


# glibc's malloc raises its mmap threshold, and with it (twice that) the size of
# free memory it keeps at the top of the heap, to the largest block it has freed
# by munmap, up to 32 MB. An evaluation of the fuzzy loop on 10,000 scenarios
# frees a few MB of temporaries; below the threshold glibc shrinks and regrows
# the heap over and over (hundreds of page faults per RK4 step). Allocating and
# freeing one untouched 16 MB block (no page is ever touched) raises the
# threshold once, as the program's own first large temporary would; other
# allocators take it as one allocation.
_PRIMER_BYTES = 16 * 2**20
_primed = False


def _prime_allocator():
    global _primed
    if not _primed:
        np.empty(_PRIMER_BYTES // 8)          # freed at once
        _primed = True


def run_numpy(problem):
    """Integrate with numpy, one Python loop over the sub-steps.

    Floating-point overflow is not warned of: a response that diverges is
    reported once, by its non-finite outputs
    (:func:`~mrcontrol.engine.response.engine_response`), as on every engine.

    Returns
    -------
    outputs : numpy.ndarray, shape (n_rows, N, n_samples)
    states : numpy.ndarray, shape (n_states, N, n_samples), or None
    """
    _prime_allocator()
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _integrate_numpy(problem)


def _integrate_numpy(problem):
    derivative, outputs, sample = make_functions(problem.graph, np)
    grid, rows, params, flags = problem.grid, problem.rows, problem.params, problem.sample_flags
    solver = problem.solver
    x = np.array(problem.x0, dtype=float)
    n_samples = grid.time.size
    y = np.empty((len(rows), problem.size, n_samples))
    xs = np.empty((x.shape[0], problem.size, n_samples)) if problem.return_x else None
    held = sample(0.0, x, list(problem.sample_inputs[0]), params)
    for s in range(n_samples - 1):
        if xs is not None:
            xs[:, :, s] = x
        for j in range(grid.shape[1]):
            h = float(grid.steps[s, j])
            if h <= 0 and j:
                continue
            stage = problem.stage_inputs[s, j]
            # the outputs at the interval's start come from the first stage of its
            # first step (which starts there, on the sample's inputs)
            if j == 0:
                x, y[:, :, s] = rk_step(solver, derivative, x, float(grid.starts[s, j]), h,
                                        stage, params, held, rows)
            else:
                x = rk_step(solver, derivative, x, float(grid.starts[s, j]), h, stage, params,
                            held)
            if flags[s, j].any():       # renewed on the inputs at the step's end
                held = sample(float(grid.ends[s, j]), x, list(stage[-1]), params, held,
                              tuple(bool(f) for f in flags[s, j]))
    y[:, :, -1] = outputs(float(grid.time[-1]), x, list(problem.sample_inputs[-1]), params,
                          rows, held)
    if xs is not None:
        xs[:, :, -1] = x
    return y, xs


_COMPILED = {}

# From this many scenarios on, the JAX engine carries the state as rows (see
# jax_function); below it, one stacked array, whose loop has less overhead.
ROWS_FROM = 32


def _jax_scheme(solver, derivative, rows, stack, split, one_trace=False):
    """``rk(x, t0, h, stage, params, held) -> (x_new, outputs at t0)`` of a tableau.

    The first stage is traced apart from the others: it also gives the
    outputs at ``t0``, which inside a stage loop XLA would compute on every
    stage. A scheme whose stages each use only the previous slope
    (:attr:`~mrcontrol.engine.solvers.ButcherTableau.bidiagonal`: RK4,
    Bogacki-Shampine, Heun) runs its other stages as one ``lax.scan``:
    stage ``s`` evaluates the right-hand side at ``x + a[s][s-1] h k_prev``
    and ``t0 + a[s][s-1] h`` (for such a scheme ``a[s][s-1] = c[s]``) on the
    inputs at its node, and the step adds ``h * sum(b[s] k_s)``. Any other
    tableau has its stages unrolled. With ``one_trace`` such a scheme runs
    all its stages in the loop, each also giving the outputs, of which the
    first stage's are kept: the right-hand side is traced once, which halves
    the code to compile (what pays under differentiation, whose code is
    several times larger).
    """
    import jax
    import jax.numpy as jnp

    if solver.implicit:         # a linearly implicit (Rosenbrock) scheme
        return rosenbrock_scheme(solver, derivative, rows, stack, split)
    tree_map = jax.tree_util.tree_map
    count, nodes = solver.stages, solver.node_index
    c = [float(v) for v in solver.c]
    b = [float(v) for v in solver.b]

    def first(x, t0, stage, params, held):
        k1, y = derivative(t0, stack(x), list(stage[nodes[0]]), params, held, rows)
        return split(k1), y

    if solver.bidiagonal:
        coef_a = jnp.asarray([0.0] + [float(solver.a[i][i - 1]) for i in range(1, count)])
        coef_b = jnp.asarray(b)
        node = jnp.asarray(nodes)

        def rk_one_trace(x, t0, h, stage, params, held):
            def body(carry, s):
                acc, k_prev = carry
                x_stage = tree_map(lambda a, k: a + (coef_a[s] * h) * k, x, k_prev)
                k, y = derivative(t0 + coef_a[s] * h, stack(x_stage), list(stage[node[s]]),
                                  params, held, rows)
                k = split(k)
                return (tree_map(lambda a, q: a + coef_b[s] * q, acc, k), k), y

            # zeros that depend on x: under forward-mode differentiation their
            # tangents are then nonzero from the start, so JAX's scan traces the
            # stage loop once instead of twice (finding which tangents are nonzero)
            zero = tree_map(lambda q: 0.0 * q, x)
            (acc, _), ys = jax.lax.scan(body, (zero, zero), jnp.arange(count))
            return tree_map(lambda a, q: a + h * q, x, acc), ys[0]

        if one_trace:
            return rk_one_trace

        def rk(x, t0, h, stage, params, held):
            k1, y = first(x, t0, stage, params, held)

            def body(carry, s):
                acc, k_prev = carry
                x_stage = tree_map(lambda a, k: a + (coef_a[s] * h) * k, x, k_prev)
                k = split(derivative(t0 + coef_a[s] * h, stack(x_stage),
                                     list(stage[node[s]]), params, held))
                return (tree_map(lambda a, q: a + coef_b[s] * q, acc, k), k), None

            start = tree_map(lambda q: coef_b[0] * q, k1)
            (acc, _), _ = jax.lax.scan(body, (start, k1), jnp.arange(1, count))
            return tree_map(lambda a, q: a + h * q, x, acc), y

        return rk

    a = [[float(v) for v in row] for row in solver.a]

    def rk(x, t0, h, stage, params, held):
        k1, y = first(x, t0, stage, params, held)
        slopes = [k1]
        for i in range(1, count):
            x_stage = x
            for j, q in enumerate(a[i]):
                if q:
                    x_stage = tree_map(lambda v, k, q=q: v + (q * h) * k, x_stage, slopes[j])
            slopes.append(split(derivative(t0 + c[i] * h, stack(x_stage),
                                           list(stage[nodes[i]]), params, held)))
        acc = tree_map(lambda q: b[0] * q, slopes[0])
        for i in range(1, count):
            if b[i]:
                acc = tree_map(lambda v, k, q=b[i]: v + q * k, acc, slopes[i])
        return tree_map(lambda v, q: v + h * q, x, acc), y

    return rk


def jax_function(graph, rows, return_x, layout="rows", materialize=None, solver=RK4,
                 checkpoint=False, one_trace=False):
    """The (uncompiled) JAX function of a graph: ``run(x0, params, grid arrays, inputs)``.

    ``run(x0, params, time, starts, steps, ends, flags, stage_inputs,
    sample_inputs)`` returns ``(outputs, states)`` with outputs of shape
    ``(n_samples, n_rows, N)`` (states ``None`` unless ``return_x``).

    Each step of the ``solver``'s scheme (a
    :class:`~mrcontrol.engine.solvers.ButcherTableau`, RK4 by default)
    evaluates its first stage, which also gives the outputs at the step's
    start, and then a ``lax.scan`` over its other stages, so the right-hand
    side is traced twice, not once per stage, and each stage's
    derivative is a loop-carried value: XLA on CPU compiles
    every derivative row as its own fused loop, which recomputes the
    intermediates the rows share (the damper force, the controller), and
    unrolled stages would make each row recompute the earlier stages' as well.

    With ``layout="rows"`` the state is carried as a tuple of ``(N,)`` rows,
    not one ``(n, N)`` array, which XLA fuses better for many scenarios; for
    a few scenarios the stacked layout's loop has less overhead.
    The rows layout also stores each block's outputs once per evaluation
    (``materialize`` of :func:`~mrcontrol.engine.core.make_functions`; pass
    ``materialize`` to choose, as ``benchmarks/engine_costs.py`` does).

    Sampled leaves (:func:`mrcontrol.sampled`) keep their held outputs in the
    loop carry; a sub-step whose ``flags`` are set renews them
    (``lax.cond``, so the held blocks run only at their sample instants).

    With ``checkpoint`` (for reverse-mode differentiation), each output
    interval is a ``jax.checkpoint``: the backward pass keeps only the loop
    carry (state and held outputs) of every interval and recomputes the
    interval's steps, in place of storing every intermediate of every step.
    ``one_trace`` traces the right-hand side once per step, not twice (see
    ``_jax_scheme``), which halves the code that a derivative compiles.
    """
    import jax
    import jax.numpy as jnp

    materialize = layout == "rows" if materialize is None else materialize
    derivative, outputs, sample = make_functions(graph, jnp, materialize=materialize)
    n = graph.nstates

    def stack(x):
        if layout != "rows":
            return x
        return jnp.stack(x)                 # rows only for systems with states (_compiled)

    def split(x):
        return x if layout != "rows" else tuple(x[k] for k in range(n))

    rk = _jax_scheme(solver, derivative, rows, stack, split, one_trace)

    def step(carry, item, params):
        x, held = carry
        t0, h, t_end, flag, stage = item
        x, y = rk(x, t0, h, stage, params, held)
        if held:
            def renew(x, held):         # on the inputs at the step's end (the last node)
                return sample(t_end, stack(x), list(stage[-1]), params, held,
                              tuple(flag[j] for j in range(len(held))))

            held = jax.lax.cond(jnp.any(flag), renew, lambda x, held: held, x, held)
        return (x, held), y

    def run(x0, params, time, starts, steps, ends, flags, stage_inputs, sample_inputs):
        held0 = sample(time[0], x0, list(sample_inputs[0]), params)
        n_intervals = starts.shape[0]
        # The outputs at the start of an interval come from the first stage of
        # its first step (it starts there, on the sample's inputs), so the loop
        # is evaluated four times per step, not five; the last sample comes from
        # one more interval of zero-length steps at the end, on the last
        # sample's inputs. The stage inputs are indexed, not copied.
        last_stage = jnp.broadcast_to(sample_inputs[-1][None, None],
                                      stage_inputs.shape[1:3] + sample_inputs.shape[1:])

        def interval(carry, item):
            t_starts, h, t_ends, flag, index = item
            stage = jnp.where(index < n_intervals,
                              stage_inputs[jnp.minimum(index, n_intervals - 1)], last_stage)
            x_start = stack(carry[0])
            carry, ys = jax.lax.scan(lambda c, it: step(c, it, params), carry,
                                     (t_starts, h, t_ends, flag, stage))
            return carry, ((ys[0], x_start) if return_x else (ys[0], None))

        def last(a, value):
            return jnp.concatenate([a, jnp.broadcast_to(value, a.shape[1:])[None]], axis=0)

        _, (ys, xs) = jax.lax.scan(
            jax.checkpoint(interval, prevent_cse=False) if checkpoint else interval,
            (split(x0), held0),
            (last(starts, time[-1]), last(steps, 0.0), last(ends, time[-1]),
             last(flags, False), jnp.arange(n_intervals + 1)))
        return ys, xs

    return run


def _layout(graph, size):
    # (a system without states has no rows to carry)
    return "rows" if size >= ROWS_FROM and graph.nstates else "stacked"


def _compiled(graph, rows, return_x, size, solver=RK4):
    import jax

    layout = _layout(graph, size)
    key = (graph.key, rows, return_x, layout, solver)
    fn = _COMPILED.get(key)
    if fn is None:
        run = jax_function(graph, rows, return_x, layout, solver=solver)

        def samples_last(*args):
            # python-control's layout, transposed by XLA on the worker's thread
            ys, xs = run(*args)
            return jax.numpy.moveaxis(ys, 0, -1), \
                None if xs is None else jax.numpy.moveaxis(xs, 0, -1)

        fn = _COMPILED[key] = jax.jit(samples_last)
    return fn


def jax_arguments(problem):
    """The runtime arguments of :func:`jax_function` for a problem, as JAX arrays."""
    import jax.numpy as jnp

    # Per-scenario values as (N,) arrays, the others as 0-d arrays: both are
    # arguments (a new value reuses the compiled code) and scalars stay cheap.
    params = {k: jnp.asarray(v, dtype=jnp.float64) for k, v in problem.params.items()}
    grid = problem.grid
    arrays = (grid.time, grid.starts, grid.steps, grid.ends)
    return (jnp.asarray(problem.x0, dtype=jnp.float64), params,
            *(jnp.asarray(a, dtype=jnp.float64) for a in arrays),
            jnp.asarray(problem.sample_flags, dtype=bool),
            jnp.asarray(problem.stage_inputs, dtype=jnp.float64),
            jnp.asarray(problem.sample_inputs, dtype=jnp.float64))


_WARM = set()


def _shapes(problem):
    """The compiled function and argument shapes of a problem (what a JAX trace depends on)."""
    params = tuple(sorted((k, np.shape(v)) for k, v in problem.params.items()))
    return (problem.graph.key, problem.rows, problem.return_x,
            _layout(problem.graph, problem.size), problem.solver, problem.x0.shape,
            problem.grid.shape, problem.stage_inputs.shape, problem.sample_inputs.shape,
            problem.sample_flags.shape, params)


def is_warm(problem):
    """Whether :func:`run_jax` has already compiled the function for this problem's shapes."""
    return _shapes(problem) in _WARM


def run_jax(problem):
    """Integrate with the JAX-compiled function of the problem's structure.

    Returns
    -------
    outputs : numpy.ndarray, shape (n_rows, N, n_samples)
    states : numpy.ndarray, shape (n_states, N, n_samples), or None
    """
    import jax

    with jax.enable_x64(True):
        fn = _compiled(problem.graph, problem.rows, problem.return_x, problem.size,
                       problem.solver)
        ys, xs = fn(*jax_arguments(problem))
        _WARM.add(_shapes(problem))
        # read-only views of JAX's buffers (run_problem copies them into its result)
        ys = np.asarray(ys)
        xs = None if xs is None else np.asarray(xs)
    return ys, xs

"""One right-hand side and one Runge-Kutta step for every engine.

:func:`make_functions` turns a :class:`~mrcontrol.engine.graph.SystemGraph`
into ``derivative(t, x, u, params)`` and ``outputs(t, x, u, params, rows)``
over batches (``x`` of shape ``(n_states, N)``, ``u`` a list of ``(N,)``
external inputs), written with the array namespace ``xp`` given (numpy or
jax.numpy): each stage calls the blocks' own output functions in the
schedule's order, forms every block input from the interconnect's linear
maps, then calls the update functions.

:class:`TimeGrid` is the fixed-step grid: output samples every ``dt``,
``dt / step`` steps between samples, each step cut where a road (or fault)
breakpoint falls inside it, so that no jump is ever integrated across; the
sub-steps of an output interval are padded to the same count with
zero-length steps (which change nothing), so the compiled loop has fixed
shapes. :func:`rk_step` is one step of any explicit scheme
(:class:`~mrcontrol.engine.solvers.ButcherTableau`), or of a linearly
implicit one (:class:`~mrcontrol.engine.solvers.RosenbrockTableau`,
:func:`rosenbrock_step`, for stiff systems); :func:`sample_flags`
marks the sub-steps that end on a sample instant of a sampled block (its
held outputs are renewed there).
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np

from ..blocks.declaration import namespace

__all__ = ["make_functions", "TimeGrid", "rk_step", "rosenbrock_step", "rosenbrock_scheme",
           "jacobian", "step_plan", "sample_flags", "sample_instants"]


def make_functions(graph, xp, materialize=False):
    """``(derivative, outputs, sample)`` of a system graph for the namespace ``xp``.

    ``derivative(t, x, u, params, held=(), rows=None)`` and ``outputs(t, x,
    u, params, rows, held=())`` take the held outputs of the graph's sampled leaves
    (:attr:`SystemGraph.sampled`) in place of calling their output functions;
    with ``rows``, ``derivative`` also returns those system outputs from the
    same evaluation (``(dx, outputs)``), which is how the engines record the
    outputs at the start of a step without evaluating the loop again;
    ``sample(t, x, u, params)`` computes those outputs afresh (a tuple of
    ``(n_outputs, N)`` arrays, one per sampled leaf).

    With ``materialize`` (JAX only), each block's outputs are computed once per
    evaluation and stored, as the numpy engine does. XLA's fusion on a CPU
    copies an elementwise producer into every fusion that consumes it, so a
    block output read by several others would be computed again in each (the
    paper's fuzzy controller in four fused loops per stage). A conditional is
    a boundary that XLA does not fuse across, so each block's outputs pass
    through one, ``lax.cond`` on ``isfinite(t)``, whose other branch (never
    taken: the engines' times are finite) gives NaN outputs (integer outputs
    unchanged). It pays for many scenarios only, so the JAX engine passes it
    for its rows layout (``backends.ROWS_FROM`` scenarios and more);
    ``benchmarks/engine_costs.py`` measures both.
    """
    leaves, schedule, leaf_inputs = graph.leaves, graph.schedule, graph.leaf_inputs
    stored = _stored_outputs(xp) if materialize else None
    # rows of one shape into one array: numpy's constructor has a fraction of
    # np.stack's overhead on small rows
    stack = np.array if xp is np else xp.stack
    stateful = [b for b, leaf in enumerate(leaves) if leaf.updfcn is not None]
    sampled = {b: j for j, b in enumerate(graph.sampled)}
    # Blocks whose inputs are all known at their last output call: their update
    # function gets the same input array (built once per evaluation, not twice),
    # or is not called where the block declares its derivative among its outputs.
    known, complete = set(), {}
    for b, taken in schedule:
        complete[b] = all(term in known for terms in leaf_inputs[b] for term, _ in terms
                          if term[0] == "y")
        known.update(("y", b, k) for k in taken)
    reuse = {b for b in stateful if complete.get(b)}

    def combine(terms, y, u, zero):
        total = None
        for term, gain in terms:
            value = y[term[1]][term[2]] if term[0] == "y" else u[term[1]]
            if value is None:
                continue          # not known yet, and not needed by the outputs taken
            value = value if gain == 1.0 else gain * value
            total = value if total is None else total + value
        return zero if total is None else total

    def row(value, zero):
        # one row of the batch shape (a block's rows may be numbers or broadcast)
        shape = getattr(value, "shape", None)
        return value if shape == zero.shape else xp.broadcast_to(xp.asarray(value), zero.shape)

    def block_inputs(b, y, u, zero):
        rows = [combine(terms, y, u, zero) for terms in leaf_inputs[b]]
        if not rows:
            return xp.zeros((0, zero.shape[0]))
        return stack([row(r, zero) for r in rows])

    def signals(t, x, u, params, held=(), fresh=None, renew=None, inputs=None):
        zero = xp.zeros(x.shape[1:])
        y = [[None] * len(leaf.depends) for leaf in leaves]
        for b, taken in schedule:
            leaf = leaves[b]
            if held and b in sampled and renew is None:
                out = held[sampled[b]]
            else:
                u_b = block_inputs(b, y, u, zero)
                out = leaf.outfcn(t, x[leaf.states], u_b, params)
                if stored is not None:
                    out = stored(t, out)
                if inputs is not None and b in reuse:
                    inputs[b] = (u_b, out)
                if fresh is not None and b in sampled:
                    if isinstance(out, (tuple, list)):        # a block's rows
                        out = stack([row(r, zero) for r in out])
                    out = xp.asarray(out)
                    out = out[:, None] if out.ndim == 1 else out
                    out = xp.broadcast_to(out, (leaf.block.noutputs,) + x.shape[1:])
                    if renew is not None:     # renewed where due, else the held value
                        j = sampled[b]
                        out = xp.where(renew[j], out, held[j])
                    fresh[b] = out
            for k in taken:
                y[b][k] = row(out[k], zero)
        return y, zero

    def output_rows(y, u, zero, rows):
        if not rows:
            return xp.zeros((0,) + zero.shape)
        return stack([row(combine(graph.outputs[r], y, u, zero), zero) for r in rows])

    def derivative(t, x, u, params, held=(), rows=None):
        inputs = {}
        y, zero = signals(t, x, u, params, held, inputs=inputs)
        parts = []                  # the state derivative, row by row, stacked once
        for b in stateful:
            leaf = leaves[b]
            if b in inputs and leaf.derivative_outputs is not None:
                out = inputs[b][1]          # the derivative is among the block's outputs
                parts.extend(row(out[k], zero) for k in leaf.derivative_outputs)
                continue
            u_b = inputs[b][0] if b in inputs else block_inputs(b, y, u, zero)
            dx = leaf.updfcn(t, x[leaf.states], u_b, params)
            if not isinstance(dx, (tuple, list)):
                dx = xp.reshape(dx, (leaf.block.nstates, zero.shape[0]))
            parts.extend(row(dx[k], zero) for k in range(leaf.block.nstates))
        dx = stack(parts) if parts else 0.0 * x
        return dx if rows is None else (dx, output_rows(y, u, zero, rows))

    def outputs(t, x, u, params, rows, held=()):
        y, zero = signals(t, x, u, params, held)
        return output_rows(y, u, zero, rows)

    def sample(t, x, u, params, held=(), renew=None):
        """Outputs of the sampled leaves at ``t``: all afresh, or where ``renew[j]``.

        With ``renew`` (one flag per sampled leaf), a leaf not due keeps its
        held output, and a leaf that is due reads the held outputs of the
        others (a block sampled at another rate holds its value in between).
        """
        if not graph.sampled:
            return ()
        fresh = {}
        signals(t, x, u, params, held, fresh, renew)
        return tuple(fresh[b] for b in graph.sampled)

    return derivative, outputs, sample


def _stored_outputs(xp):
    """``stored(t, out)``: ``out`` passed through a conditional (see :func:`make_functions`)."""
    import jax

    def nan_like(value):
        value = xp.asarray(value)
        return xp.full_like(value, xp.nan) if xp.issubdtype(value.dtype, xp.inexact) else value

    def nan(out):
        return jax.tree_util.tree_map(nan_like, out)

    def stored(t, out):
        return jax.lax.cond(xp.isfinite(t), lambda o: o, nan, out)

    return stored


@functools.cache
def step_plan(tableau):
    """How :func:`rk_step` combines the slopes of ``tableau``.

    Returns ``(stages, update)``: for each stage ``(c, node, combination)``
    and for the step's update one ``combination``, where a combination is
    ``(denominator, ((j, weight), ...))`` with the slopes ``j`` whose
    coefficient is not zero. With exact (rational) coefficients the
    denominator is their least common one and the weights are integers, so
    the increment is ``(h / denominator) * sum(weight * k_j)``: RK4's update
    is ``(h / 6) * (k1 + 2 k2 + 2 k3 + k4)``. Otherwise the denominator is
    ``None`` and the weights are the coefficients (``h * sum(a_j k_j)``).
    """
    def combination(row):
        terms = [(j, q) for j, q in enumerate(row) if q != 0]
        if all(isinstance(q, Fraction) for _, q in terms):
            d = math.lcm(*(q.denominator for _, q in terms)) if terms else 1
            return d, tuple((j, int(q * d)) for j, q in terms)
        return None, tuple((j, float(q)) for j, q in terms)

    stages = tuple((float(c), node, combination(row))
                   for c, node, row in zip(tableau.c, tableau.node_index, tableau.a))
    return stages, combination(tableau.b)


def _increment(x, h, combination, slopes):
    """``x`` plus the combination of ``slopes`` over a step ``h``."""
    denominator, terms = combination
    if not terms:
        return x
    total = None
    for j, w in terms:
        value = slopes[j] if w == 1 else w * slopes[j]
        total = value if total is None else total + value
    return x + (h if denominator is None else h / denominator) * total


def rk_step(tableau, derivative, x, t0, h, stage, params, held=(), rows=None):
    """One step of the explicit Runge-Kutta scheme ``tableau`` from ``t0`` of length ``h``.

    ``stage`` has shape ``(len(tableau.nodes), n_inputs, R)``: the external
    inputs at the scheme's nodes (:attr:`~mrcontrol.engine.solvers.ButcherTableau.nodes`;
    the step's start as its right limit, its end as its left limit); ``held``
    the held outputs of sampled leaves (constant over the step). Written with
    array operators only, for numpy or JAX arrays. With ``rows``, returns
    ``(x_new, outputs at t0)``, the outputs from the first stage's
    evaluation. A linearly implicit tableau steps with :func:`rosenbrock_step`.
    """
    if tableau.implicit:
        return rosenbrock_step(tableau, derivative, x, t0, h, stage, params, held, rows)
    stages, update = step_plan(tableau)
    slopes, y0 = [], None
    for i, (c, node, combination) in enumerate(stages):
        u = [row for row in stage[node]]
        x_i = _increment(x, h, combination, slopes)
        t = t0 if c == 0 else t0 + c * h
        if i == 0 and rows is not None:
            k, y0 = derivative(t, x_i, u, params, held, rows)
        else:
            k = derivative(t, x_i, u, params, held)
        slopes.append(k)
    x_new = _increment(x, h, update, slopes)
    return x_new if rows is None else (x_new, y0)


def jacobian(derivative, t, x, u, params, held=(), rows=None, rate=None):
    """``(f, outputs, J, f_t)``: the derivative at ``(t, x)``, its Jacobian and time rate.

    ``J`` has shape ``(N, n, n)``, ``J[k, i, j] = d f_i / d x_j`` of scenario
    ``k`` (the scenarios are independent); ``outputs`` are the system
    outputs ``rows`` from the same evaluation; ``f_t`` is the rate of ``f``
    along time with the inputs moving at ``rate`` (one row per input, or
    ``None`` for ``f_t = 0``). On JAX arrays all are exact: forward-mode
    derivatives, one per state and one for ``f_t``, in one vectorised
    evaluation (differentiable again, for :func:`jax.grad` through a
    simulation). On numpy arrays they are forward differences, one
    evaluation per state (steps ``sqrt(eps) (1 + |x_j|)``) and one for ``f_t``.
    """
    xp = namespace(x)
    n, size = x.shape
    rows = () if rows is None else rows
    if xp is np:
        f0, y0 = derivative(t, x, u, params, held, rows)
        f_t = 0.0 * f0
        if rate is not None and any(np.any(r != 0) for r in rate):
            dt = 1e-8 * max(1.0, abs(t))
            dt = (t + dt) - t
            moved = [row + dt * r for row, r in zip(u, rate)]
            f_t = (derivative(t + dt, x, moved, params, held) - f0) / dt
        return f0, y0, _difference_jacobian(derivative, t, x, u, params, held, f0), f_t
    import jax

    inputs = xp.stack(u) if u else xp.zeros((0, size))

    def f(state, time, signals):
        return derivative(time, state, [row for row in signals], params, held, rows)

    rates = 0.0 * inputs if rate is None else xp.broadcast_to(xp.stack(rate), inputs.shape)
    tangent_x = xp.concatenate([xp.broadcast_to(xp.eye(n)[:, :, None], (n, n, size)),
                                xp.zeros((1, n, size))])
    tangent_t = xp.concatenate([xp.zeros(n), xp.ones(1)])
    tangent_u = xp.concatenate([xp.zeros((n,) + inputs.shape), rates[None]])
    time = xp.asarray(t, dtype=x.dtype)
    (f0, y0), (cols, _) = jax.vmap(
        lambda a, b, c: jax.jvp(f, (x, time, inputs), (a, b, c)),
        out_axes=((None, None), (0, 0)))(tangent_x, tangent_t, tangent_u)
    # cols[j, i, k] = d f_i / d x_j in scenario k; the last is f_t
    return f0, y0, xp.transpose(cols[:n], (2, 1, 0)), cols[n]


def _difference_jacobian(derivative, t, x, u, params, held, f0):
    """The Jacobian ``(N, n, n)`` by differences on both sides, all in one evaluation.

    The ``2 n`` shifted states are scenarios of one batch (the per-scenario
    inputs, parameters and held outputs repeated). Of the forward and the
    backward difference, the smaller where they agree in sign and 0 where
    not (minmod): across a switch of the loop (a current that jumps from 0
    to its maximum between two states a rounding apart) one of them is huge
    and the derivative the scheme needs is the other.
    """
    n, size = x.shape
    delta = np.sqrt(np.finfo(float).eps) * (1.0 + np.abs(x))
    count = 2 * n

    def tiled(value):
        value = np.asarray(value)
        if size > 1 and value.ndim and value.shape[-1] == size:
            return np.tile(value, (1,) * (value.ndim - 1) + (count,))
        return value

    shifted = np.tile(x, (1, count)).reshape(n, count, size)
    for j in range(n):
        shifted[j, j] += delta[j]
        shifted[j, n + j] -= delta[j]
    values = derivative(t, shifted.reshape(n, count * size), [tiled(r) for r in u],
                        {k: tiled(v) if isinstance(v, np.ndarray) else v
                         for k, v in params.items()}, tuple(tiled(h) for h in held))
    values = np.asarray(values).reshape(n, count, size)
    forward = (values[:, :n] - f0[:, None]) / delta[None]      # [i, j, k]
    backward = (f0[:, None] - values[:, n:]) / delta[None]
    small = np.where(np.abs(forward) <= np.abs(backward), forward, backward)
    return np.where(forward * backward > 0, small, 0.0).transpose(2, 0, 1)


def rosenbrock_step(tableau, derivative, x, t0, h, stage, params, held=(), rows=None):
    """One step of the linearly implicit scheme ``tableau`` from ``t0`` of length ``h``.

    Forms ``W = I / (gamma h) - J`` with the Jacobian of the whole system at
    the step's start (:func:`jacobian`), inverts it once per scenario, and
    solves each stage with it (:class:`~mrcontrol.engine.solvers.RosenbrockTableau`).
    Arguments and returns as :func:`rk_step`; a step of length 0 returns
    ``x`` (the grid's padding), without a division by zero.
    """
    xp = namespace(x)
    n = x.shape[0]
    h_safe = xp.where(h > 0, h, 1.0)
    index = tableau.node_index
    inputs = [[row for row in stage[k]] for k in range(len(tableau.nodes))]
    rate = None
    if inputs[0]:
        rate = [sum(w * values[m] for w, values in zip(tableau.rate_weights, inputs)) / h_safe
                for m in range(len(inputs[0]))]
    f0, y0, jac, f_t = jacobian(derivative, t0, x, inputs[index[0]], params, held, rows, rate)
    inverse = xp.linalg.inv(xp.eye(n) / (tableau.gamma * h_safe) - jac)

    def solve(r):       # (n, N) -> (n, N), scenario by scenario
        return xp.transpose(xp.matmul(inverse, xp.transpose(r)[:, :, None])[:, :, 0])

    slopes = []
    for i in range(tableau.stages):
        if i == 0:
            f = f0
        else:
            x_i = x
            for j, q in enumerate(tableau.a[i]):
                if q:
                    x_i = x_i + q * slopes[j]
            f = derivative(t0 + tableau.alpha[i] * h_safe, x_i, inputs[index[i]], params, held)
        for j, q in enumerate(tableau.c[i]):
            if q:
                f = f + (q / h_safe) * slopes[j]
        if tableau.gammas[i]:
            f = f + (tableau.gammas[i] * h_safe) * f_t
        slopes.append(solve(f))
    x_new = x
    for q, k in zip(tableau.m, slopes):
        if q:
            x_new = x_new + q * k
    x_new = xp.where(h > 0, x_new, x)
    return x_new if rows is None else (x_new, y0)


def rosenbrock_scheme(tableau, derivative, rows, stack, split):
    """The JAX engine's step ``rk(x, t0, h, stage, params, held) -> (x_new, outputs)``.

    :func:`rosenbrock_step` on the stacked state; ``stack`` and ``split``
    convert the engine's state layout (see
    :func:`mrcontrol.engine.backends.jax_function`).
    """
    def rk(x, t0, h, stage, params, held):
        x_new, y = rosenbrock_step(tableau, derivative, stack(x), t0, h, stage, params, held,
                                   rows)
        return split(x_new), y

    return rk


class TimeGrid:
    """Output samples and integration sub-steps aligned to breakpoints.

    Parameters
    ----------
    duration, dt, step : float
        Simulated time, output period and largest integration step (s);
        ``dt`` must be a multiple of ``step``.
    breakpoints : iterable of float
        Times where an input jumps or kinks; no step straddles one.

    Attributes
    ----------
    time : numpy.ndarray, shape (n_samples,)
        Output sample times ``0, dt, ...``.
    starts, steps : numpy.ndarray, shape (n_samples - 1, m)
        Start time and length of every sub-step of every output interval.
    """

    def __init__(self, duration, dt, step, breakpoints=()):
        ratio = dt / step
        if abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
            raise ValueError(f"dt ({dt!r} s) must be a multiple of step ({step!r} s)")
        ratio = max(int(round(ratio)), 1)
        n_intervals = int(math.floor(duration / dt + 1e-9))
        if n_intervals < 1:
            raise ValueError(f"duration ({duration!r} s) must be at least dt ({dt!r} s)")
        self.time = np.arange(n_intervals + 1) * dt
        uniform = self.time[:-1, None] + np.arange(ratio + 1)[None, :] * (dt / ratio)
        uniform[:, -1] = self.time[1:]
        inside = {}
        tol = 1e-9 * dt
        for b in sorted({float(b) for b in breakpoints}):
            s = int(math.floor(b / dt))
            if not (0 <= s < n_intervals):
                continue
            if np.min(np.abs(uniform[s] - b)) > tol:
                inside.setdefault(s, []).append(b)
        extra = max((len(v) for v in inside.values()), default=0)
        m = ratio + extra
        edges = np.empty((n_intervals, m + 1))
        edges[:, :ratio + 1] = uniform
        edges[:, ratio + 1:] = uniform[:, -1:]
        for s, points in inside.items():
            row = np.sort(np.concatenate([uniform[s], points]))
            edges[s, :len(row)] = row
            edges[s, len(row):] = row[-1]
        self.starts = edges[:, :-1]
        self.steps = np.diff(edges, axis=1)
        self.ends = edges[:, 1:]

    @property
    def shape(self):
        """``(n_intervals, sub-steps per interval)``."""
        return self.steps.shape

    def stage_times(self, nodes):
        """Times of the stage inputs, shape ``(n_intervals, m, len(nodes))``.

        ``nodes`` are fractions of each sub-step in ``[0, 1]`` (a scheme's
        :attr:`~mrcontrol.engine.solvers.ButcherTableau.nodes`): 0 is the
        sub-step's start, 1 its end, taken just before it (the left limit,
        so that a jump at the end belongs to the next sub-step).
        """
        times = []
        for node in nodes:
            if node == 0:
                times.append(self.starts)
            elif node == 1:
                times.append(np.nextafter(self.ends, -np.inf))
            else:
                times.append(self.starts + node * self.steps)
        return np.stack(times, axis=-1)


def sample_flags(grid, periods):
    """Which sub-steps end on a sample instant, per sampled block.

    Parameters
    ----------
    grid : TimeGrid
        Its sub-steps must end on every instant ``k * period`` (pass the
        instants as breakpoints).
    periods : sequence of float
        Sample time (s) of each sampled block.

    Returns
    -------
    numpy.ndarray of bool, shape (n_intervals, m, len(periods))
        ``True`` where a sub-step of non-zero length ends on ``k * period``.
    """
    flags = np.zeros(grid.shape + (len(periods),), dtype=bool)
    tol = 1e-9 * float(grid.time[1] - grid.time[0])
    for j, period in enumerate(periods):
        k = np.round(grid.ends / period)
        flags[..., j] = (np.abs(grid.ends - k * period) <= tol) & (grid.steps > 0) & (k > 0)
    return flags


def sample_instants(duration, periods):
    """Every sample instant ``k * period`` in ``(0, duration)`` of the given periods."""
    out = set()
    for period in periods:
        count = int(math.floor(duration / period + 1e-9))
        out.update(float(k * period) for k in range(1, count + 1) if k * period < duration)
    return out

"""From public arguments to a :class:`~mrcontrol.engine.backends.Problem`, checked first.

Every check runs before any simulation: the engine name, the parameter keys
(python-control's ``<block>_<name>`` keys, an unknown one is an error that
lists the valid ones) and values (each block's own constructor rule, per
scenario), the scenario count, the roads, the initial state, the grid, the
memory the results will need, and the work and memory of the integration
(:func:`~mrcontrol.engine.guards.check_work`).
"""

from __future__ import annotations

import collections
import math
import numbers
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .. import config
from ..blocks.checks import positive, real_array
from ..blocks.declaration import block_info
from ..roads.profiles import check_road
from .backends import ENGINES, Problem, available_engines, is_warm
from .core import TimeGrid, sample_flags, sample_instants
from .graph import system_graph
from .guards import check_work
from .solvers import get_solver

__all__ = ["default_step", "engine_name", "choose_engine", "choose_solver",
           "check_params", "prepare", "problems", "run_problem", "sampled_inputs"]

# Stage inputs per chunk stay below this (bytes); larger batches run in chunks.
# The JAX loop costs a fixed time per step plus a time per scenario, so its
# chunks should be large: 1 GiB holds about 1,700 scenarios of 20 s at 1 ms steps.
_STAGE_BYTES = 2**30


def default_step(system, dt=None):
    """The fixed step (s) for a system: 1 ms, or the smallest a block declares.

    With an output period ``dt``, the largest step at most that which divides
    ``dt`` (``dt / ceil(dt / step)``), so any ``dt`` works without ``step=``.
    """
    hints = [info.max_step for leaf in system_graph(system).leaves
             if (info := block_info(leaf.block)) is not None and info.max_step is not None]
    step = min([config.defaults["engine.step"], *hints])
    if dt is not None:
        step = dt / math.ceil(dt / step * (1 - 1e-9))
    return step


def engine_name(engine):
    """``engine`` checked to be a name (a ``str``) or ``None``; the engine is checked later."""
    if engine is not None and not isinstance(engine, str):
        raise TypeError(f"engine must be one of {', '.join(map(repr, ENGINES))} or None, "
                        f"got {type(engine).__name__}")
    return engine


def choose_engine(engine, graph):
    """The engine to run ``graph`` on: ``engine``, or the fastest that can for ``None``."""
    engine = engine_name(engine)
    if engine is None:
        if "jax" in available_engines() and not graph.unsupported():
            return "jax"
        return "numpy"
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(map(repr, ENGINES))} or None, "
                         f"got {engine!r}")
    if engine == "python-control" and graph.sampled:
        names = ", ".join(repr(graph.leaves[b].name) for b in graph.sampled)
        raise ValueError(
            f"engine 'python-control' cannot hold the outputs of the sampled block(s) {names} "
            "between samples (its adaptive solver has no zero-order hold); use "
            "engine='numpy' or 'jax', or build the loop without sample_time")
    if engine not in available_engines():
        raise ValueError(f"engine {engine!r} is not installed here; install JAX "
                         "(pip install jax) or use engine='numpy'")
    if engine == "jax" and graph.unsupported():
        names = ", ".join(map(repr, graph.unsupported()))
        raise ValueError(
            f"engine 'jax' cannot run block(s) {names}: their functions are not declared "
            "generic over the array namespace. Write them with xp = "
            "array_api_compat.array_namespace(x, u) instead of numpy and build them with "
            "mrcontrol.blocks.make_block (array_api=True), or use engine='numpy' or "
            "'python-control'")
    return engine


def choose_solver(solver, engine, graph=None):
    """The fixed-step scheme for ``engine``: a tableau, or ``None`` for python-control.

    ``solver`` is a name of :data:`mrcontrol.engine.solvers.SOLVERS`, a
    :class:`~mrcontrol.engine.solvers.ButcherTableau`, or ``None`` for
    ``mrcontrol.config.defaults["engine.solver"]`` (``STIFF_SOLVER`` where
    the ``graph`` has stiff states). The python-control engine integrates
    with :func:`scipy.integrate.solve_ivp` and refuses any explicit
    ``solver``. An explicit scheme chosen for a graph with stiff states
    warns: it runs at the declared step, where it is stable or not, but not
    accurate.
    """
    stiff = graph is not None and bool(graph.stiff)
    tableau = get_solver(solver, stiff=stiff)
    if stiff and solver is not None and not tableau.implicit and engine != "python-control":
        names = ", ".join(graph.system.state_labels[k] for k in graph.stiff)
        warnings.warn(f"solver {tableau.name!r} is explicit, and blocks of this system declare "
                      f"stiff states ({names}): its results may be inaccurate at any practical "
                      "step; leave solver=None for the linearly implicit 'ros3', or check with "
                      "mrcontrol.engine.step_convergence", UserWarning, stacklevel=4)
    if engine == "python-control":
        if solver is not None:
            raise ValueError(
                f"solver {tableau.name!r} applies to the fixed-step engines ('numpy', 'jax'); "
                "the python-control engine integrates with scipy's solve_ivp: choose its "
                "method with solve_ivp_method=")
        return None
    return tableau


def _numeric(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_params(graph, params, argument="params", numbers_only=True):
    """Validated parameter overrides: ``{key: float or array}`` and the batch size they set.

    ``numbers_only`` (the fixed-step engines) also requires every default
    to be a real number; python-control takes any value a block accepts.

    Returns
    -------
    values : dict
        Every parameter key of the system with its value (defaults merged).
    size : int or None
        The length of the per-scenario arrays, ``None`` if all are scalars.
    """
    defaults = graph.params()
    if params is None:
        params = {}
    if not isinstance(params, dict):
        raise TypeError(f"{argument} must be a dict of python-control parameters keyed "
                        f"'<block>_<name>' (e.g. 'plant_m_s'), got {type(params).__name__}")
    unknown = [k for k in params if k not in defaults]
    if unknown:
        raise ValueError(
            f"{argument}: unknown parameter(s) {', '.join(map(repr, unknown))}; the system's "
            f"parameters are {', '.join(sorted(defaults)) or 'none'}")
    ranges = graph.param_ranges()
    values, sizes = dict(defaults), set()
    for key, value in params.items():
        arr = real_array(value, f"{argument}[{key!r}]", **ranges.get(key, {}))
        if arr.ndim > 1:
            raise ValueError(f"{argument}[{key!r}] must be a number or a 1-D array of one "
                             f"value per scenario, got shape {arr.shape}")
        if arr.ndim == 1:
            if arr.size == 0:
                raise ValueError(f"{argument}[{key!r}] is empty; give at least one value")
            sizes.add(arr.size)
        values[key] = float(arr) if arr.ndim == 0 else arr
    if len(sizes) > 1:
        raise ValueError(f"{argument}: per-scenario arrays must all have the same length, "
                         f"got lengths {sorted(sizes)}")
    bad = [k for k, v in values.items() if not _numeric(v) and not isinstance(v, np.ndarray)]
    if bad and numbers_only:
        raise ValueError(f"parameters {bad} are not numbers; the engines need real scalar "
                         "parameters (use engine='python-control')")
    return values, (sizes.pop() if sizes else None)


def _roads(roads, argument):
    if isinstance(roads, (list, tuple)):
        if not roads:
            raise ValueError(f"{argument} is empty; give a road or a list of roads")
        return [check_road(r, argument=f"{argument}[{k}]") for k, r in enumerate(roads)]
    return check_road(roads, argument=argument)


def _sample(source, times, label):
    """A source (float, Road or list of Roads) at ``times``, shape ``times.shape + (R,)``."""
    if isinstance(source, float):
        return np.full((*times.shape, 1), source)
    sources = source if isinstance(source, list) else [source]
    flat = times.ravel()
    out = np.empty((flat.size, len(sources)))
    for k, road in enumerate(sources):
        out[:, k] = sample_road(road, flat, label if len(sources) == 1 else f"{label}[{k}]")
    return out.reshape(*times.shape, len(sources))


def sample_road(road, times, argument):
    """``road(times)`` checked: real, finite, one value per time; errors name the road."""
    function = getattr(road, "function", None)     # a plain callable wrapped by check_road
    try:
        if function is None:
            values = np.asarray(road(times))
        else:
            try:
                values = np.asarray(function(times))
            except (TypeError, ValueError):
                # A scalar-only function (e.g. one with ``if t > t0``): one call per time.
                values = np.asarray([function(float(t)) for t in times])
    except Exception as error:  # a user's callable: report which input failed, and how
        raise ValueError(f"{argument}: the road raised {type(error).__name__}: {error}") \
            from error
    if values.dtype == object or not np.issubdtype(values.dtype, np.number) or \
            np.issubdtype(values.dtype, np.complexfloating) or values.dtype == bool:
        raise TypeError(f"{argument} must return real heights (m), got dtype {values.dtype}")
    if values.shape != times.shape:
        try:
            values = np.broadcast_to(values, times.shape)
        except ValueError:
            raise ValueError(f"{argument} returned shape {values.shape} for {times.shape[0]} "
                             "times; a road must return one height per time") from None
    bad = ~np.isfinite(values)
    if bad.any():
        raise ValueError(f"{argument} returned a non-finite value ({float(values[bad][0])!r}) at "
                         f"t = {times[bad][0]:.6g} s")
    return values.astype(float)


def prepare(system, roads, duration, *, n=None, params=None, inputs=None, x0=None,
            road_input="x_r", outputs=None, dt=1e-3, step=None, return_x=False,
            engine=None, single=False, solver=None):
    """Check every argument and build the problem (not yet sampled).

    ``solver`` is the fixed-step scheme (:func:`choose_solver`).

    Every engine runs from this one problem: the fixed-step engines from its
    grid, the python-control engine (:mod:`.reference`) between its
    breakpoints.

    With ``single=True`` (:func:`mrcontrol.simulate`) the problem is one
    scenario: a list of roads is a ``TypeError`` and a parameter array of
    more than one value a ``ValueError``, both pointing to
    :func:`mrcontrol.simulate_batch`; a parameter array of one value counts
    as that value.

    Returns
    -------
    spec : dict
        ``graph``, ``engine``, ``grid``, ``sources``, ``params`` (every key,
        defaults merged), ``given_params`` (the keys given, checked),
        ``breakpoints`` (the sorted times inside the window where a road, an
        input or a block switches), ``x0``, ``rows``, ``n``, ``return_x``,
        ``solver`` (a tableau; ``None`` on the python-control engine).
    """
    graph = system_graph(system)
    engine = choose_engine(engine, graph)
    tableau = choose_solver(solver, engine, graph)
    duration = positive(duration, "duration")
    dt = positive(dt, "dt")
    if dt > duration:
        raise ValueError(f"dt must be <= duration ({duration!r} s), got {dt!r}")
    step = default_step(system, dt) if step is None else positive(step, "step")
    if step > dt * (1 + 1e-9):
        raise ValueError(f"step must be <= dt ({dt!r} s), got {step!r}")
    if duration / dt > 1e12:
        raise ValueError(f"duration / dt = {duration / dt:.3g} samples cannot be simulated; "
                         "choose a larger dt or a shorter duration")
    if not isinstance(return_x, bool):
        raise TypeError(f"return_states must be True or False, got {return_x!r}")
    if inputs is not None and not isinstance(inputs, dict):
        raise TypeError(f"inputs must be a dict {{input name: number or road}}, got "
                        f"{type(inputs).__name__}")
    labels = list(system.input_labels)
    if not isinstance(road_input, str):
        raise TypeError(f"road_input must be an input name (str), got {road_input!r}")
    if road_input not in labels:
        raise ValueError(f"road_input: the system has no input {road_input!r}; its inputs are "
                         f"{', '.join(labels) or 'none'}")
    if single and isinstance(roads, (list, tuple)):
        raise TypeError("road must be one road; use mrcontrol.simulate_batch for several")
    sources = {road_input: _roads(roads, "road" if single else "roads")}
    for key, value in (inputs or {}).items():
        if key not in labels:
            raise ValueError(f"inputs: the system has no input {key!r}; its inputs are "
                             f"{', '.join(labels)}")
        if key == road_input:
            raise ValueError(f"inputs: {key!r} is the road input; pass it as road")
        if (single and isinstance(value, (list, tuple))
                or isinstance(value, np.ndarray) and value.ndim > 0):
            raise TypeError(f"inputs[{key!r}] must be one number or one road" + (
                "; use mrcontrol.simulate_batch for one road per scenario" if single
                else " (or a list of roads, one per scenario)"))
        sources[key] = _roads(value, f"inputs[{key!r}]") if callable(value) or \
            isinstance(value, (list, tuple)) else float(real_array(value, f"inputs[{key!r}]"))
    values, size = check_params(graph, params, numbers_only=engine != "python-control")
    if single:
        for key in [k for k, v in values.items() if isinstance(v, np.ndarray)]:
            if values[key].size > 1:
                raise ValueError(
                    f"params[{key!r}] holds {values[key].size} values, but simulate runs "
                    "one scenario; use mrcontrol.simulate_batch for one value per scenario")
            values[key] = float(values[key][0])
        size = None
    sizes = {len(s) for s in sources.values() if isinstance(s, list)}
    if size is not None:
        sizes.add(size)
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, numbers.Integral):
            raise TypeError(f"n must be an integer number of scenarios, got {n!r}")
        if not 1 <= n <= 10**9:
            raise ValueError(f"n must be >= 1 (and at most 1e9), got {n!r}")
        sizes.add(int(n))
    if len(sizes) > 1:
        raise ValueError("the number of scenarios is ambiguous: the roads, the per-scenario "
                         f"parameter arrays and n give {sorted(sizes)}")
    count = sizes.pop() if sizes else 1
    if outputs is None:
        rows = tuple(range(system.noutputs))
    else:
        from ..model.signals import check_signal_names

        names = check_signal_names(outputs, system.output_labels, "outputs")
        if not names:
            raise ValueError("outputs is empty; name at least one output, or pass None for "
                             "all of them")
        rows = tuple(system.output_labels.index(s) for s in names)
    n_samples = int(math.floor(duration / dt + 1e-9)) + 1
    need = 8 * count * n_samples * (len(rows) + (system.nstates if return_x else 0))
    limit = config.defaults["engine.max_result_bytes"]
    if need > limit:
        raise ValueError(
            f"the results need {need / 2**30:.1f} GiB ({count} scenario(s) x {n_samples} "
            f"samples x {len(rows)} outputs), more than the limit of "
            f"{limit / 2**30:.3g} GiB (mrcontrol.config.defaults['engine.max_result_bytes']); "
            "choose fewer outputs (outputs=), a larger "
            "dt, a shorter duration or fewer scenarios")
    state = np.zeros((system.nstates, count))
    if x0 is not None:
        given = real_array(x0, "x0")
        if given.shape == (system.nstates,):
            state = np.repeat(given[:, None], count, axis=1)
        elif given.shape == (system.nstates, count):
            state = given
        else:
            raise ValueError(f"x0 must have shape ({system.nstates},) or "
                             f"({system.nstates}, {count}), got {given.shape}")
    breaks = {b for s in sources.values() if not isinstance(s, float)
              for road in (s if isinstance(s, list) else [s]) for b in road.breakpoints}
    breaks |= {float(b) for leaf in graph.leaves
               for b in getattr(leaf.block, "breakpoints", ())}
    periods = [graph.leaves[b].sample_time for b in graph.sampled]
    if periods and duration / min(periods) > 1e8:
        raise ValueError(f"duration / sample_time = {duration / min(periods):.3g} samples "
                         "cannot be simulated; choose a larger sample_time")
    breaks |= sample_instants(duration, periods)
    breaks = sorted(b for b in breaks if 0 < b < duration)
    # the work and the step grid's memory, before the grid is built: the grid's
    # times, the stage times and the inputs at each node of the scheme
    # (a breakpoint between the grid's steps adds one)
    nodes, ratio = len(tableau.nodes) if tableau is not None else 3, max(round(dt / step), 1)
    extra = sum(abs(b * ratio / dt - round(b * ratio / dt)) > 1e-9 * ratio for b in breaks)
    check_work(math.floor(duration / dt + 1e-9) * ratio + extra,
               count, system.nstates, step_bytes=8 * (4 + nodes * (1 + len(labels))),
               caller="simulate" if single else "simulate_batch",
               hint="a larger step (step=), a shorter duration or fewer scenarios")
    grid = TimeGrid(duration, dt, step, breaks)
    flags = sample_flags(grid, periods)
    return {"graph": graph, "engine": engine, "grid": grid, "sources": sources,
            "sample_flags": flags,
            "params": values, "given_params": {k: values[k] for k in params or {}},
            "breakpoints": tuple(breaks), "x0": state, "rows": rows, "n": count,
            "return_x": return_x,
            "labels": labels,
            "names": {lab: f"input {lab!r}" for lab in labels}, "solver": tableau}


# The JAX engine runs its chunks concurrently, one per core: XLA on a CPU
# spreads one loop of a thousand scenarios poorly over cores, and a compiled
# call releases the GIL (MRCONTROL_JAX_WORKERS=1 runs the chunks in turn). A
# batch is split so that every worker has a chunk, but no chunk is smaller than
# this (a chunk's loop has a fixed cost per step).
_PARALLEL_MIN = 64


def _chunks(n, per_scenario, stage_points, largest, parallel=1):
    size = max(1, min(n, _STAGE_BYTES // max(1, 8 * stage_points))) if per_scenario else n
    if largest is not None:
        size = min(size, largest)
    if parallel > 1 and n >= parallel * _PARALLEL_MIN:
        size = min(size, -(-n // parallel))
    size = -(-n // -(-n // size))          # balanced: chunks of equal size, padded least
    return [(start, min(start + size, n)) for start in range(0, n, size)], size


def _chunk_plan(spec):
    """``(chunks, size)`` of a spec: the ``(start, stop)`` of each chunk, and their size."""
    grid = spec["grid"]
    per_scenario = any(isinstance(s, list) for s in spec["sources"].values())
    jax = spec["engine"] == "jax"
    nodes = len(spec["solver"].nodes) if spec["solver"] is not None else 3
    return _chunks(spec["n"], per_scenario, nodes * grid.steps.size + grid.time.size,
                   config.defaults["engine.jax_chunk"] if jax else None,
                   config.jax_workers() if jax else 1)


def problems(spec):
    """The problem of each chunk of scenarios, inputs sampled: ``(start, stop, problem)``.

    Chunks are padded to one size (repeating their last scenario), so a
    compiled engine sees one shape.
    """
    grid, labels = spec["grid"], spec["labels"]
    stage_times = grid.stage_times(spec["solver"].nodes)
    chunks, size = _chunk_plan(spec)
    for start, stop in chunks:
        pad = size - (stop - start)

        def part(value, start=start, stop=stop, pad=pad):
            if isinstance(value, np.ndarray) and value.ndim == 1:
                piece = value[start:stop]
                return np.concatenate([piece, np.repeat(piece[-1:], pad)])
            return value

        def source(label, start=start, stop=stop, pad=pad):
            s = spec["sources"].get(label, 0.0)
            if isinstance(s, list):
                s = s[start:stop] + [s[stop - 1]] * pad
            return s

        names = spec["names"]
        stage = _stack_inputs([_sample(source(lab), stage_times, names[lab])
                               for lab in labels], stage_times.shape)
        sample = _stack_inputs([_sample(source(lab), grid.time, names[lab])
                                for lab in labels], grid.time.shape)
        x0 = spec["x0"][:, start:stop]
        x0 = np.concatenate([x0, np.repeat(x0[:, -1:], pad, axis=1)], axis=1)
        yield start, stop, Problem(
            graph=spec["graph"], grid=grid, x0=x0,
            params={k: part(v) for k, v in spec["params"].items()}, stage_inputs=stage,
            sample_inputs=sample, rows=spec["rows"], return_x=spec["return_x"],
            sample_flags=spec["sample_flags"], solver=spec["solver"])


def _stack_inputs(columns, shape):
    """Sampled inputs ``(..., R_k)`` stacked to ``(..., n_inputs, R)``, shared ones broadcast."""
    if not columns:
        return np.zeros((*shape, 0, 1))
    width = max(c.shape[-1] for c in columns)
    return np.stack([np.broadcast_to(c, (*shape, width)) for c in columns], axis=-2)


def sampled_inputs(spec):
    """The external inputs of a one-scenario problem at the output samples, ``(n_in, n_t)``."""
    time = spec["grid"].time
    return np.stack([_sample(spec["sources"].get(lab, 0.0), time, spec["names"][lab])[:, 0]
                     for lab in spec["labels"]]) if spec["labels"] else np.zeros((0, time.size))


def run_problem(spec, run):
    """Run every chunk with ``run(problem)`` and join the results.

    On the JAX engine the chunks run concurrently, one per core
    (:func:`mrcontrol.config.jax_workers`), at most that many sampled at a time; the first runs
    alone while its shape is not compiled yet, so it is compiled once.

    Returns ``(outputs, states)`` of shapes ``(n_rows, N, n_samples)`` and
    ``(n_states, N, n_samples)`` (or ``None``): the arrays of a single chunk
    as ``run`` returned them (when writable), or else the chunks copied into
    one pair of arrays as each chunk ends.
    """
    joined = _Joined(spec["n"])
    count = config.jax_workers() if spec["engine"] == "jax" else 1
    parts = problems(spec)              # each chunk's inputs sampled when it is reached
    if count == 1 or len(_chunk_plan(spec)[0]) == 1:    # (one chunk: on this thread)
        for start, stop, problem in parts:
            joined.add(start, stop, run(problem))
    else:
        with ThreadPoolExecutor(count) as pool:
            pending, started = collections.deque(), 0
            for start, stop, problem in parts:
                if len(pending) >= count:
                    joined.add(*_finished(pending.popleft()))
                pending.append((start, stop, pool.submit(run, problem)))
                started += 1
                if started == 1 and not is_warm(problem):
                    joined.add(*_finished(pending.popleft()))       # compiles the shape
            while pending:              # (a result is released once it is copied)
                joined.add(*_finished(pending.popleft()))
    return joined.y, joined.x


class _Joined:
    """The chunks' results in one pair of arrays, filled as the chunks end."""

    def __init__(self, n):
        self.n, self.y, self.x = n, None, None

    def add(self, start, stop, result):
        y, x = result
        if (start == 0 and stop == self.n and y.shape[1] == self.n and y.flags.writeable
                and (x is None or x.flags.writeable)):
            self.y, self.x = y, x       # one chunk, writable (JAX's are views of its buffers)
            return
        if self.y is None:
            self.y = np.empty((y.shape[0], self.n, y.shape[2]))
            self.x = None if x is None else np.empty((x.shape[0], self.n, x.shape[2]))
        self.y[:, start:stop] = y[:, :stop - start]
        if x is not None:
            self.x[:, start:stop] = x[:, :stop - start]


def _finished(item):
    start, stop, future = item
    return start, stop, future.result()

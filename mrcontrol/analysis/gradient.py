"""Gradients of simulated metrics with respect to block parameters, by autodiff.

:func:`metric_gradient` differentiates a metric of one simulation -- a
traceable metric of the registry by name (``"rms:a_p"``, ``"peak:F_MR"``:
the same reduction that evaluates it on a response,
:attr:`mrcontrol.metrics.Metric.reduction`), or any function of the response
written with array operations -- with respect to named python-control
parameters, through the whole JAX-compiled fixed-step simulation: on one
road, or as the mean over a batch of roads and parameter draws (a Monte Carlo
estimate of the expected metric).

Two modes. Forward mode carries one tangent per parameter through the
simulation as extra columns of the batch: each column block simulates the
same scenarios, its tangent is that of one parameter, so a gradient costs one
batched forward simulation of ``len(params)`` times the scenarios, with no
memory of the past steps. Reverse mode runs the simulation, then back through
it with every output interval checkpointed (``jax.checkpoint``: the backward
pass recomputes an interval's steps from its stored state); its cost does not
grow with the number of parameters. On a CPU, the backward pass of the fuzzy
controller's right-hand side splits into many more kernels than the forward
one, so for a few scenarios and parameters forward mode is several times
faster, and reverse mode pays only for many parameters
(:data:`FORWARD_PARAMETERS`, ``benchmarks/bench_gradient.py``).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..blocks.checks import flag, real_array
from ..config import jax_workers
from ..engine.backends import ROWS_FROM, jax_arguments, jax_function
from ..engine.prepare import prepare, problems
from ..metrics.registry import get_metric, traceable_metrics

__all__ = ["metric_gradient", "TracedResponse", "GRADIENT_MODES",
           "FORWARD_PARAMETERS"]


@dataclass
class TracedResponse:
    """What a metric callable of :func:`metric_gradient` receives.

    Attributes
    ----------
    time : array, shape (n_samples,)
        Sample times (s).
    outputs : dict of array, shape (n_samples,)
        Every output of the system by name, as arrays of the engine's
        namespace (JAX arrays under differentiation): write the metric with
        ``xp = array_api_compat.array_namespace(...)`` or ``jax.numpy``.
    scenario : int or integer array, optional
        Index of the scenario in the batch (the order of the roads and
        draws; a JAX integer under differentiation), to read values of the
        scenario's own, e.g. ``baseline[response.scenario]``.
    """

    time: object
    outputs: dict
    scenario: object = None

    def __post_init__(self):
        if not isinstance(self.outputs, dict) or \
                not all(isinstance(k, str) for k in self.outputs):
            raise TypeError(f"outputs must be a dict of arrays by signal name, got "
                            f"{type(self.outputs).__name__}")
        if isinstance(self.time, (str, bytes, dict, bool)) or self.time is None or \
                not hasattr(self.time, "__len__"):
            raise TypeError(f"time must be an array of sample times, got {self.time!r}")
        # Concrete (numpy) values are checked; traced (JAX) ones cannot be.
        if isinstance(self.time, (list, tuple, np.ndarray)):
            real_array(self.time, "time")
        for name, value in self.outputs.items():
            if isinstance(value, (list, tuple, np.ndarray, float, int)):
                real_array(value, f"outputs[{name!r}]")
        scenario = self.scenario
        integral = isinstance(scenario, np.ndarray) and np.issubdtype(scenario.dtype, np.integer)
        if isinstance(scenario, (bool, float, str, bytes, list, tuple, dict, set)) or (
                isinstance(scenario, np.ndarray) and not integral):
            raise TypeError(f"scenario must be the index of the scenario (an integer >= 0 or "
                            f"an integer array), got {type(scenario).__name__}")
        if (isinstance(scenario, int) or integral) and np.any(np.asarray(scenario) < 0):
            raise ValueError(f"scenario must be >= 0, got {scenario!r}")


_CACHE = {}
_ROWS = {}                  # the output rows a callable metric reads
_CACHE_SIZE = 16            # compiled gradients kept, the oldest dropped first

#: Differentiation modes of :func:`metric_gradient`.
GRADIENT_MODES = ("forward", "reverse")

#: Up to this many parameters, ``mode=None`` differentiates in forward mode:
#: on a CPU a tangent costs about twice the simulation, and a reverse pass
#: through the fuzzy loop about 10 to 35 times (``benchmarks/bench_gradient.py``).
FORWARD_PARAMETERS = 12


class _Reads(dict):
    """The outputs of a probe of a callable metric: records the names it reads."""

    def __init__(self, values):
        super().__init__(values)
        self.read = set()

    def __getitem__(self, name):
        self.read.add(name)
        return super().__getitem__(name)

    def get(self, name, default=None):
        self.read.add(name)
        return super().get(name, default)

    def _all(self):
        self.read.update(super().keys())

    def keys(self):
        self._all()
        return super().keys()

    def values(self):
        self._all()
        return super().values()

    def items(self):
        self._all()
        return super().items()

    def __iter__(self):
        self._all()
        return super().__iter__()


def _read_rows(metric, labels, samples):
    """The output rows a callable metric reads, found by tracing it on shapes only.

    A gradient records and differentiates only these outputs (the fuzzy loop
    has dozens); a metric that cannot be probed gets every output.
    """
    import jax

    read = set()

    def probe(time):
        outputs = _Reads(dict.fromkeys(labels, time))     # traced samples of that shape
        response = TracedResponse(time, outputs, jax.numpy.asarray(0))
        outputs.read.clear()                  # (the response's own checks read them all)
        value = metric(response)
        read.update(outputs.read)
        return value

    try:
        with jax.enable_x64(True):
            jax.eval_shape(probe, jax.ShapeDtypeStruct((samples,), jax.numpy.float64))
    except Exception:           # the metric's own error comes from the real evaluation
        return tuple(range(len(labels)))
    return tuple(r for r, name in enumerate(labels) if name in read) or (0,)


def _metric_function(metric, labels, samples):
    """Output rows, the traced function and a cache key of ``metric`` (private)."""
    if callable(metric):
        # probed once per metric and layout: an optimiser calls with the same metric
        key = (metric, tuple(labels), samples)
        rows = _ROWS.get(key)
        if rows is None:
            if len(_ROWS) >= _CACHE_SIZE:
                del _ROWS[next(iter(_ROWS))]
            rows = _ROWS[key] = _read_rows(metric, labels, samples)
        return rows, metric, ("callable", metric)
    if not isinstance(metric, str):
        raise TypeError("metric must be a traceable metric name of the registry "
                        f"({', '.join(traceable_metrics())}) or a callable of the "
                        f"response, got {metric!r}")
    try:
        entry = get_metric(metric)
    except ValueError as error:
        raise ValueError(f"metric: {str(error).removeprefix('name: ')}") from None
    if not entry.traceable:
        raise ValueError(f"metric {metric!r} cannot be traced by JAX; traceable metrics are "
                         f"{', '.join(traceable_metrics())}, or pass a callable")
    if entry.signal not in labels:
        raise ValueError(f"metric {metric!r}: the system has no output {entry.signal!r}; its "
                         f"outputs are {', '.join(labels)}")

    def function(response):
        return entry.traced(response.outputs)

    return (labels.index(entry.signal),), function, entry.name


def _checked(params, draws, mode):
    """The differentiated keys, the draws and the mode, checked before any compilation."""
    if not isinstance(params, dict) or not params:
        raise ValueError("params must name at least one parameter to differentiate, e.g. "
                         "{'controller_c_sky': 3000.0}")
    for key, value in params.items():
        if np.ndim(value) != 0:
            raise ValueError(f"params[{key!r}] must be one value (the point where the "
                             f"gradient is taken), got shape {np.shape(value)}; per-scenario "
                             "values of other parameters go in draws")
    draws = {} if draws is None else draws
    if not isinstance(draws, dict):
        raise TypeError(f"draws must be a dict {{parameter key: values per scenario}}, got "
                        f"{draws!r}")
    both = sorted(set(params) & set(draws))
    if both:
        raise ValueError(f"draws: {both} are differentiated (in params); a parameter is "
                         "either differentiated or drawn")
    if mode is not None and mode not in GRADIENT_MODES:
        raise ValueError(f"mode must be one of {', '.join(GRADIENT_MODES)} or None, got "
                         f"{mode!r}")
    return tuple(params), draws


def _tile(value, copies, shared=1):
    """``value`` repeated ``copies`` times along its last (scenario) axis, unless shared.

    A value of no axis, or whose last axis has length ``shared``, is one for
    every scenario (parameters: 0-d; sampled inputs: one column).
    """
    import jax.numpy as jnp

    if jnp.ndim(value) == 0 or value.shape[-1] == shared:
        return value
    return jnp.tile(value, (1,) * (jnp.ndim(value) - 1) + (copies,))


def _with_aux(returned):
    """A ``has_aux`` metric's ``(value, aux)``, checked (shapes are known when traced)."""
    if not (isinstance(returned, tuple) and len(returned) == 2 and
            isinstance(returned[1], dict) and all(isinstance(k, str) for k in returned[1])):
        raise TypeError(f"has_aux: the metric must return (value, aux) with aux a dict of "
                        f"scalars by name, got {type(returned).__name__}")
    value, aux = returned
    for name, item in {"value": value, **{f"aux[{k!r}]": v for k, v in aux.items()}}.items():
        if np.ndim(item) != 0:
            raise TypeError(f"has_aux: the metric's {name} must be a scalar, got shape "
                            f"{np.shape(item)}")
    return value, aux


def _compiled(spec, labels, rows, function, metric_key, names, mode, size, has_aux):
    """The jitted ``(total, gradient, aux totals)`` of one chunk of ``size`` scenarios."""
    import jax
    import jax.numpy as jnp

    count = len(names)
    columns = count * size if mode == "forward" else size
    layout = "rows" if columns >= ROWS_FROM and spec["graph"].nstates else "stacked"
    key = (spec["graph"].key, rows, metric_key, names, spec["solver"], mode, size, has_aux)
    compiled = _CACHE.get(key)
    if compiled is not None:
        return compiled
    run = jax_function(spec["graph"], rows, False, layout, solver=spec["solver"],
                       checkpoint=mode == "reverse", one_trace=True)

    def total(time, ys, weights, index):
        # the weighted sums over the scenarios (columns of ys) of the metric and of
        # its auxiliary values
        def one(y, scenario):
            outputs = {labels[r]: y[:, i] for i, r in enumerate(rows)}
            value = function(TracedResponse(time, outputs, scenario))
            return _with_aux(value) if has_aux else (value, {})

        value, aux = jax.vmap(one, in_axes=(2, 0))(ys, index)
        return jnp.sum(weights * value), {k: jnp.sum(weights * v) for k, v in aux.items()}

    if mode == "reverse":
        def objective(theta, weights, index, x0, base, *arrays):
            merged = dict(base)
            merged.update({k: jnp.broadcast_to(v, (size,)) for k, v in theta.items()})
            ys, _ = run(x0, merged, *arrays)
            return total(arrays[0], ys, weights, index)

        value_and_grad = jax.value_and_grad(objective, has_aux=True)

        def reverse(*args):
            (value, aux), grad = value_and_grad(*args)
            return value, grad, aux

        compiled = jax.jit(reverse)
    else:
        def compiled_forward(theta, weights, index, x0, base, *arrays):
            # one column block per parameter, each with the tangent of that parameter
            time = arrays[0]
            tiled = [*arrays[:-2], *(_tile(a, count) for a in arrays[-2:])]
            merged = {k: _tile(v, count, shared=None) for k, v in base.items()}
            columns = {k: jnp.full((count * size,), theta[k]) for k in names}
            tangents = {k: jnp.repeat(jnp.eye(count)[i], size) for i, k in enumerate(names)}

            def simulate(values):
                # (x0 made to depend on theta: its tangent is nonzero from the start,
                # so each scan of the simulation is traced once, see _jax_scheme)
                start = jnp.tile(x0, (1, count)) + 0.0 * values[names[0]]
                return run(start, {**merged, **values}, *tiled)[0]

            ys, dys = jax.jvp(simulate, (columns,), (tangents,))
            primal = ys[:, :, :size]
            value, aux = total(time, primal, weights, index)
            grad = {k: jax.jvp(lambda y: total(time, y, weights, index)[0], (primal,),
                               (dys[:, :, i * size:(i + 1) * size],))[1]
                    for i, k in enumerate(names)}
            return value, grad, aux

        compiled = jax.jit(compiled_forward)
    if len(_CACHE) >= _CACHE_SIZE:            # (each tune call brings a metric of its own)
        del _CACHE[next(iter(_CACHE))]
    _CACHE[key] = compiled
    return compiled


def metric_gradient(system, road, duration, *, metric="rms:a_p", params, dt=1e-3,
                    step=None, inputs=None, x0=None, road_input="x_r", return_value=False,
                    solver=None, draws=None, mode=None, has_aux=False):
    """Derivatives of a simulated metric with respect to block parameters.

    On one road the metric of that simulation; on a list of roads, or with
    ``draws`` of other parameters, the mean of the metric over the
    scenarios (a Monte Carlo estimate of its expectation), and its gradient.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        A system every block of which runs on JAX (mrcontrol's do).
    road : Road or callable, or a list of them
        The road, or one road per scenario.
    duration : float
        Simulated time (s).
    metric : str or callable, optional
        A traceable metric of the registry by name (default ``"rms:a_p"``;
        ``"rms:<signal>"`` or ``"peak:<signal>"``, see
        :func:`mrcontrol.metrics.traceable_metrics`), or a callable
        ``metric(response) -> scalar`` of a :class:`TracedResponse` (one
        scenario, whose index it holds), written with array operations.
    params : dict
        The parameters to differentiate with respect to, keyed
        ``<block>_<name>`` (e.g. ``{"controller_vs_scale": 0.5}``), each at
        one value, shared by every scenario: where the gradient is taken.
    dt, step : float, optional
        Output period and integration step (s), as for
        :func:`mrcontrol.simulate`.
    inputs, x0, road_input : optional
        As for :func:`mrcontrol.simulate_batch`.
    return_value : bool, optional
        Also return the metric's value (the mean over the scenarios);
        ``True`` or ``False``, not any truthy value.
    solver : str or ButcherTableau, optional
        Fixed-step scheme, as for :func:`mrcontrol.simulate`; by default
        ``mrcontrol.config.defaults["engine.solver"]`` (``"rk4"``).
    draws : dict, optional
        Values per scenario of parameters that are not differentiated
        (``{"plant_m_s": masses}``, one value per road, or any number of
        values on one road), as ``params`` of :func:`mrcontrol.simulate_batch`.
    mode : {None, "forward", "reverse"}, optional
        ``"forward"`` carries one tangent per parameter through the
        simulation, as extra columns of the batch (no memory of the past
        steps; it costs about two batched simulations of ``len(params)``
        times the scenarios); ``"reverse"`` runs the simulation once and
        back through it, each output interval checkpointed (its cost does not
        grow with the number of parameters, but on a CPU it is 10 to 35
        forward simulations; the memory is one state per output sample and
        scenario). ``None`` (default): forward up to
        :data:`FORWARD_PARAMETERS` parameters, reverse beyond.
    has_aux : bool, optional
        The callable ``metric`` returns ``(value, aux)``, ``aux`` a dict of
        scalars computed along (not differentiated), as ``has_aux`` of
        :func:`jax.value_and_grad`; they are averaged over the scenarios as
        the value is, and returned last. ``True`` or ``False``.

    Returns
    -------
    dict
        ``{key: d metric / d parameter}`` as floats; with ``return_value``,
        ``(value, gradient)``; with ``has_aux``, the averaged ``aux`` as a
        dict of floats is appended: ``(gradient, aux)`` or
        ``(value, gradient, aux)``.

    Raises
    ------
    ValueError
        If JAX is not installed, a block cannot run on JAX, a key is unknown,
        a value is out of range or not a scalar, a key is both differentiated
        and drawn, the mode is unknown, or the metric is unknown or not
        traceable (the message lists the traceable ones), or ``has_aux`` is
        set for a metric given by name.
    TypeError
        If a flag is not a bool, or a ``has_aux`` metric does not return
        ``(value, aux)`` of a scalar and a dict of scalars by name.
    """
    import jax

    return_value = flag(return_value, "return_value")
    has_aux = flag(has_aux, "has_aux")
    if has_aux and not callable(metric):
        raise ValueError(f"has_aux: a metric given by name ({metric!r}) has no auxiliary "
                         "values; pass a callable returning (value, aux)")
    names, draws = _checked(params, draws, mode)
    spec = prepare(system, road, duration, params={**params, **draws}, inputs=inputs, x0=x0,
                   road_input=road_input, dt=dt, step=step, engine="jax", solver=solver)
    labels = list(system.output_labels)
    rows, function, metric_key = _metric_function(metric, labels, spec["grid"].time.size)
    spec["rows"] = rows
    n = spec["n"]
    if mode is None:
        mode = "forward" if len(names) <= FORWARD_PARAMETERS else "reverse"
    value, gradient, aux = 0.0, dict.fromkeys(names, 0.0), {}
    with jax.enable_x64(True):
        jobs = []
        for start, stop, problem in problems(spec):
            size = problem.size
            compiled = _compiled(spec, labels, rows, function, metric_key, names, mode, size,
                                 has_aux)
            weights = jax.numpy.asarray(np.arange(size) < stop - start, dtype=float)
            index = jax.numpy.asarray(np.minimum(start + np.arange(size), stop - 1))
            theta = {k: jax.numpy.asarray(float(spec["params"][k])) for k in names}
            jobs.append((compiled, theta, (weights, index), jax_arguments(problem)))
        for total, grad, extra in _run_chunks(jobs):
            value += float(total)
            for k in names:
                gradient[k] += float(grad[k])
            for k, v in extra.items():
                aux[k] = aux.get(k, 0.0) + float(v)
    value /= n
    gradient = {k: v / n for k, v in gradient.items()}
    aux = {k: v / n for k, v in aux.items()}
    if not (np.isfinite(value) and all(np.isfinite(v) for v in gradient.values())):
        raise ValueError(f"the metric or its gradient is not finite at {params!r}")
    if not all(np.isfinite(v) for v in aux.values()):
        raise ValueError(f"has_aux: an auxiliary value is not finite at {params!r}: {aux}")
    if has_aux:
        return (value, gradient, aux) if return_value else (gradient, aux)
    return (value, gradient) if return_value else gradient


def _run_chunks(jobs):
    """Each chunk's ``(total, gradient, aux)``; the first alone (it compiles), the others on
    threads."""
    import jax

    def one(job):
        compiled, theta, (weights, index), args = job
        with jax.enable_x64(True):            # (a thread of its own)
            return compiled(theta, weights, index, *args)

    first = one(jobs[0])
    if len(jobs) == 1:
        return [first]
    with ThreadPoolExecutor(min(len(jobs) - 1, jax_workers())) as pool:
        return [first, *pool.map(one, jobs[1:])]

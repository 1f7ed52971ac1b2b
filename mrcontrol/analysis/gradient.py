"""Gradients of simulated metrics with respect to block parameters, by autodiff.

:func:`metric_gradient` differentiates a metric of one simulation -- a
traceable metric of the registry by name (``"rms:a_p"``, ``"peak:F_MR"``:
the same reduction that evaluates it on a response,
:attr:`mrcontrol.metrics.Metric.reduction`), or any function of the response
written with array operations -- with respect to named python-control
parameters, through the whole JAX-compiled fixed-step simulation (reverse mode
through the ``lax.scan``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks.checks import real_array
from ..engine.backends import jax_arguments, jax_function
from ..engine.prepare import prepare, problems
from ..metrics.registry import get_metric, traceable_metrics

__all__ = ["metric_gradient", "TracedResponse"]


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
    """

    time: object
    outputs: dict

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


_CACHE = {}


def _metric_function(metric, labels):
    """Output rows, the traced function and a cache key of ``metric`` (private)."""
    if callable(metric):
        return tuple(range(len(labels))), metric, ("callable", metric)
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


def metric_gradient(system, road, duration, *, metric="rms:a_p", params, dt=1e-3,
                    step=None, inputs=None, x0=None, road_input="x_r", return_value=False,
                    solver=None):
    """Derivatives of a simulated metric with respect to block parameters.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        A system every block of which runs on JAX (mrcontrol's do).
    road : Road or callable
        The road.
    duration : float
        Simulated time (s).
    metric : str or callable, optional
        A traceable metric of the registry by name (default ``"rms:a_p"``;
        ``"rms:<signal>"`` or ``"peak:<signal>"``, see
        :func:`mrcontrol.metrics.traceable_metrics`), or a callable
        ``metric(response) -> scalar`` of a :class:`TracedResponse`, written
        with array operations.
    params : dict
        The parameters to differentiate with respect to, keyed
        ``<block>_<name>`` (e.g. ``{"controller_vs_scale": 0.5}``), at the
        values where the gradient is taken.
    dt, step : float, optional
        Output period and integration step (s), as for
        :func:`mrcontrol.simulate`.
    inputs, x0, road_input : optional
        As for :func:`mrcontrol.simulate`.
    return_value : bool, optional
        Also return the metric's value.
    solver : str or ButcherTableau, optional
        Fixed-step scheme, as for :func:`mrcontrol.simulate`; by default
        ``mrcontrol.config.defaults["engine.solver"]`` (``"rk4"``).

    Returns
    -------
    dict
        ``{key: d metric / d parameter}`` as floats; with ``return_value``,
        ``(value, gradient)``.

    Raises
    ------
    ValueError
        If JAX is not installed, a block cannot run on JAX, a key is unknown,
        a value is out of range or not a scalar, or the metric is unknown or
        not traceable (the message lists the traceable ones).
    """
    import jax

    if not isinstance(params, dict) or not params:
        raise ValueError("params must name at least one parameter to differentiate, e.g. "
                         "{'controller_c_sky': 3000.0}")
    spec = prepare(system, road, duration, params=params, inputs=inputs, x0=x0,
                   road_input=road_input, dt=dt, step=step, engine="jax", solver=solver)
    if spec["n"] != 1 or any(np.ndim(spec["params"][k]) for k in params):
        raise ValueError("metric_gradient differentiates one scenario: give scalar parameter "
                         "values and one road")
    labels = list(system.output_labels)
    rows, function, metric_key = _metric_function(metric, labels)
    spec["rows"] = rows
    names = tuple(params)
    (_, _, problem), = problems(spec)
    key = (spec["graph"].key, rows, metric_key, names, spec["solver"])
    with jax.enable_x64(True):
        compiled = _CACHE.get(key)
        if compiled is None:
            run = jax_function(spec["graph"], rows, False, "stacked", solver=spec["solver"])

            def objective(theta, x0, base, *arrays):
                merged = dict(base)
                merged.update({k: jax.numpy.broadcast_to(v, (1,)) for k, v in theta.items()})
                ys, _ = run(x0, merged, *arrays)
                outputs = {labels[r]: ys[:, i, 0] for i, r in enumerate(rows)}
                return function(TracedResponse(arrays[0], outputs))

            compiled = _CACHE[key] = jax.jit(jax.value_and_grad(objective))
        x0_arr, base, *arrays = jax_arguments(problem)
        theta = {k: jax.numpy.asarray(float(spec["params"][k])) for k in names}
        value, grad = compiled(theta, x0_arr, base, *arrays)
        gradient = {k: float(grad[k]) for k in names}
        value = float(value)
    if not (np.isfinite(value) and all(np.isfinite(v) for v in gradient.values())):
        raise ValueError(f"the metric or its gradient is not finite at {params!r}")
    return (value, gradient) if return_value else gradient

"""Tuning controller parameters with :mod:`scipy.optimize` on batched simulations.

The objective weighs comfort, suspension travel and tyre load, each
normalised by the passive car on the same road::

    J = w_c rms(a_p)/rms0(a_p) + w_s rms(x_s - x_us)/rms0(...) + w_t rms(F_tyre)/rms0(...)
        + penalty * sum(max(0, ratio - 1)^2 over the constrained metrics)

so that ``J = sum(w)`` for the passive car, and a constrained metric that
gets worse than the passive car's is penalised. Two methods:

``"differential_evolution"``
    Every generation of :func:`scipy.optimize.differential_evolution` is
    one batched simulation (:func:`mrcontrol.simulate_batch`), one scenario
    per candidate: global, derivative-free.
``"gradient"``
    :func:`scipy.optimize.minimize` (L-BFGS-B, within the bounds) with the
    exact gradient of ``J`` from :func:`mrcontrol.metric_gradient`
    (autodiff through the JAX simulation): local, a few dozen simulations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
import scipy.optimize

from ..blocks.checks import real, real_array
from ..engine.batch import simulate_batch
from ..loop.closedloop import closed_loop
from ..metrics.basic import rms
from .progress import progress_bar

__all__ = ["TuningResult", "tuning_objective", "tune", "DEFAULT_WEIGHTS", "TUNING_METHODS"]

#: Optimisers of :func:`tune`.
TUNING_METHODS = ("differential_evolution", "gradient")

#: Default objective weights: comfort only, with travel and tyre load held
#: to the passive car's by the constraint.
DEFAULT_WEIGHTS = {"seat_acceleration": 1.0, "suspension_travel": 0.0, "tyre_force": 0.0}

_SIGNALS = {"seat_acceleration": "a_p", "suspension_travel": "suspension_travel",
            "tyre_force": "tyre_force", "sprung_acceleration": "a_s"}


@dataclass
class TuningResult:
    """Outcome of :func:`tune`.

    Attributes
    ----------
    parameters : dict
        Best parameter values by short name (e.g. ``{"c_sky": 5200.0}``).
    block_params : dict
        The same by python-control parameter key (``"controller_c_sky"``).
    objective : float
        Objective value of the best candidate.
    ratios : dict
        RMS of each weighted or constrained metric over the passive car's,
        for the best candidate (from the batched simulation).
    optimizer : scipy.optimize.OptimizeResult
        The optimiser's own result.
    """

    parameters: dict
    block_params: dict
    objective: float
    ratios: dict
    optimizer: object = field(repr=False)

    def __post_init__(self):
        for name in ("parameters", "block_params", "ratios"):
            value = getattr(self, name)
            if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
                raise TypeError(f"{name} must be a dict keyed by name, got {value!r}")
            for key, number in value.items():
                real_array(number, f"{name}[{key!r}]")
        self.objective = real(self.objective, "objective")
        if not isinstance(self.optimizer, scipy.optimize.OptimizeResult):
            raise TypeError("optimizer must be the optimiser's scipy.optimize.OptimizeResult, "
                            f"got {self.optimizer!r}")


def tuning_objective(response, baseline, weights=None, constrained=("suspension_travel",
                     "tyre_force"), penalty=100.0):
    """Objective of :func:`tune` for each column of a batch.

    Parameters
    ----------
    response : control.TimeResponseData
        Batched (multi-trace) responses of the candidates.
    baseline : dict
        RMS of the passive car by metric key.
    weights : dict, optional
        Weights by metric key (:data:`DEFAULT_WEIGHTS`).
    constrained : sequence of str, optional
        Metrics that must not exceed the passive car's.
    penalty : float, optional
        Weight of the squared constraint violation.

    Returns
    -------
    objective : numpy.ndarray, shape (N,)
    ratios : dict of numpy.ndarray
        RMS over the baseline's, by metric key.
    """
    weights = DEFAULT_WEIGHTS if weights is None else weights
    if not isinstance(weights, dict):
        raise TypeError(f"weights must be a dict {{metric: weight}}, got {weights!r}")
    weights = {k: real(w, f"weights[{k!r}]", low=0.0) for k, w in weights.items()}
    if isinstance(constrained, str) or not isinstance(constrained, (list, tuple)) or \
            not all(isinstance(k, str) for k in constrained):
        raise TypeError(f"constrained must be a sequence of metric keys, got {constrained!r}")
    penalty = real(penalty, "penalty", low=0.0)
    keys = list(dict.fromkeys([*weights, *constrained]))
    unknown = [k for k in keys if k not in _SIGNALS]
    if unknown:
        raise ValueError(f"weights or constrained: unknown metric(s) {unknown}; available: "
                         f"{', '.join(_SIGNALS)}")
    if not isinstance(baseline, dict):
        raise TypeError(f"baseline must be a dict {{metric: RMS of the passive car}}, got "
                        f"{baseline!r}")
    missing = [k for k in keys if k not in baseline]
    if missing:
        raise ValueError(f"baseline lacks the metric(s) {missing}")
    base = {k: real(baseline[k], f"baseline[{k!r}]", low=0.0, low_open=True) for k in keys}
    if not isinstance(response, control.TimeResponseData):
        raise TypeError("response must be a control.TimeResponseData, got "
                        f"{type(response).__name__}")
    ratios = {k: np.atleast_1d(rms(response, _SIGNALS[k])) / base[k] for k in keys}
    objective = sum(w * ratios[k] for k, w in weights.items())
    for k in constrained:
        objective = objective + penalty * np.maximum(ratios[k] - 1.0, 0.0) ** 2
    return objective, ratios


def _keys(loop, bounds):
    keys = {}
    for short, pair in bounds.items():
        key = f"controller_{short}"
        if key not in loop.params:
            available = [k[len("controller_"):] for k in loop.params
                         if k.startswith("controller_")]
            raise ValueError(
                f"bounds: the controller has no parameter {short!r}; its parameters are "
                f"{', '.join(available) or 'none'}")
        try:
            low, high = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise TypeError(f"bounds[{short!r}] must be a pair (low, high)") from None
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(f"bounds[{short!r}] must be (low, high) with low < high")
        keys[short] = (key, low, high)
    return keys


def _gradient_search(loop, keys, road, duration, baseline, weights, constrained, penalty,
                     step, maxiter, callback):
    import jax.numpy as jnp

    from ..analysis.gradient import metric_gradient

    weights = DEFAULT_WEIGHTS if weights is None else weights
    used = list(dict.fromkeys([*weights, *constrained]))

    def objective_of(response):
        ratios = {k: jnp.sqrt(jnp.mean(response.outputs[_SIGNALS[k]] ** 2)) / baseline[k]
                  for k in used}
        value = sum(w * ratios[k] for k, w in weights.items())
        for k in constrained:
            value = value + penalty * jnp.maximum(ratios[k] - 1.0, 0.0) ** 2
        return value

    spans = {s: high - low for s, (_, low, high) in keys.items()}

    def fun(z):
        params = {keys[s][0]: keys[s][1] + spans[s] * z[i] for i, s in enumerate(keys)}
        value, grad = metric_gradient(loop, road, duration, metric=objective_of,
                                      params=params, step=step, return_value=True)
        return value, np.array([grad[keys[s][0]] * spans[s] for s in keys])

    return scipy.optimize.minimize(fun, np.full(len(keys), 0.5), jac=True, method="L-BFGS-B",
                                   bounds=[(0.0, 1.0)] * len(keys),
                                   options={"maxiter": maxiter}, callback=callback)


def tune(controller, bounds, road, duration, *, weights=None,
         constrained=("suspension_travel", "tyre_force"), damper=None, car=None,
         method="differential_evolution", maxiter=15, popsize=8, seed=0, step=None,
         penalty=100.0, engine=None, progress=None, **loop_options):
    """Optimise a controller's parameters on a road.

    Parameters
    ----------
    controller : control.NonlinearIOSystem
        Controller block whose python-control parameters are tuned (e.g.
        :func:`mrcontrol.skyhook` has ``c_sky``); in the loop its keys are
        ``controller_<name>``.
    bounds : dict
        ``{short name: (low, high)}``, e.g. ``{"c_sky": (500, 10000)}``.
    road : Road
        Road to tune on.
    duration : float
        Simulated time (s).
    weights : dict, optional
        Objective weights (see :func:`tuning_objective`).
    constrained : sequence of str, optional
        Metrics held to the passive car's.
    damper : optional
        As for :func:`mrcontrol.closed_loop`.
    car : QuarterCarParams, optional
        Plant parameters of the loop (``params`` of
        :func:`mrcontrol.closed_loop`).
    method : {"differential_evolution", "gradient"}, optional
        Global evolution on batched simulations (default), or L-BFGS-B with
        autodiff gradients (needs JAX; starts at the middle of the bounds).
    maxiter, popsize, seed : int, optional
        Iterations (both methods), population size and random seed
        (differential evolution; results are reproducible).
    step : float, optional
        Integration step of the simulations (s).
    penalty : float, optional
        Weight of the squared constraint violation.
    engine : {None, "numpy", "jax"}, optional
        Engine of the batched simulations of differential evolution.
    progress : bool, optional
        Show a progress bar over the iterations; ``None`` (default) shows it
        on an interactive terminal only (needs tqdm).
    **loop_options
        Passed to :func:`mrcontrol.closed_loop`.

    Returns
    -------
    TuningResult

    Raises
    ------
    ValueError
        If a parameter name is not one of the controller's (the message lists
        them), a bound is not ``low < high``, or the method is unknown.
    """
    if not bounds:
        raise ValueError("bounds must name at least one parameter")
    if method not in TUNING_METHODS:
        raise ValueError(f"method must be one of {', '.join(TUNING_METHODS)}, got {method!r}")
    loop = closed_loop(controller, damper=damper, params=car, **loop_options)
    keys = _keys(loop, bounds)
    outputs = list(dict.fromkeys(_SIGNALS.values()))
    reference = simulate_batch(closed_loop(None, params=car), road, duration, step=step,
                               outputs=outputs, engine=engine)
    baseline = {k: float(np.atleast_1d(rms(reference, s))[0]) for k, s in _SIGNALS.items()}

    def run(columns):
        columns = np.atleast_2d(columns)
        values = {keys[s][0]: columns[i] for i, s in enumerate(keys)}
        response = simulate_batch(loop, road, duration, params=values, step=step,
                                  outputs=outputs, engine=engine)
        return tuning_objective(response, baseline, weights, constrained, penalty)

    bar = progress_bar(progress, maxiter, unit="iteration", desc=f"tune ({method})")

    def advance(*_args, **_kwargs):
        bar.update(1)

    if method == "gradient":
        found = _gradient_search(loop, keys, road, duration, baseline, weights, constrained,
                                 penalty, step, maxiter, advance)
        best = np.array([keys[s][1] + (keys[s][2] - keys[s][1]) * found.x[i]
                         for i, s in enumerate(keys)])
    else:
        found = scipy.optimize.differential_evolution(
            lambda x: run(x)[0], [(low, high) for _, low, high in keys.values()],
            vectorized=True, updating="deferred", maxiter=maxiter, popsize=popsize,
            seed=seed, polish=False, tol=1e-3, callback=advance)
        best = np.atleast_1d(found.x)
    bar.close()
    value, ratios = run(best[:, None])
    parameters = {s: float(best[i]) for i, s in enumerate(keys)}
    return TuningResult(parameters=parameters,
                        block_params={keys[s][0]: v for s, v in parameters.items()},
                        objective=float(value[0]),
                        ratios={k: float(v[0]) for k, v in ratios.items()}, optimizer=found)

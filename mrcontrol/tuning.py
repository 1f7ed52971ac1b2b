"""Tuning controller parameters with :mod:`scipy.optimize` on batched simulations.

The objective weighs comfort, suspension travel and tyre load, each
normalised by the passive car on the same road::

    J = w_c rms(a_p)/rms0(a_p) + w_s rms(x_s - x_us)/rms0(...) + w_t rms(F_tyre)/rms0(...)
        + penalty * sum(max(0, ratio - 1)^2 over the constrained metrics)

so that ``J = sum(w)`` for the passive car, and a constrained metric that
gets worse than the passive car's is penalised. Every generation of
:func:`scipy.optimize.differential_evolution` is one batched simulation
(:func:`mrcontrol.simulate_batch`), one column per candidate.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from .batch import simulate_batch

__all__ = ["TuningResult", "tuning_objective", "tune", "DEFAULT_WEIGHTS"]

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


def tuning_objective(response, baseline, weights=None, constrained=("suspension_travel",
                     "tyre_force"), penalty=100.0):
    """Objective of :func:`tune` for each column of a batch.

    Parameters
    ----------
    response : BatchResponse
        Batched responses of the candidates.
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
    keys = list(dict.fromkeys([*weights, *constrained]))
    unknown = [k for k in keys if k not in _SIGNALS]
    if unknown:
        raise ValueError(f"unknown metric(s) {unknown}; available: {', '.join(_SIGNALS)}")
    ratios = {k: response.rms(_SIGNALS[k]) / baseline[k] for k in keys}
    objective = sum(w * ratios[k] for k, w in weights.items())
    for k in constrained:
        objective = objective + penalty * np.maximum(ratios[k] - 1.0, 0.0) ** 2
    return objective, ratios


def tune(controller, bounds, road, duration, *, weights=None,
         constrained=("suspension_travel", "tyre_force"), damper=None, params=None,
         maxiter=15, popsize=8, seed=0, step=5e-4, **loop_options):
    """Optimise a controller's parameters on a road with differential evolution.

    Parameters
    ----------
    controller : control.NonlinearIOSystem
        Controller block whose python-control parameters are tuned (e.g.
        :func:`mrcontrol.skyhook` has ``controller_c_sky``).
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
    damper, params : optional
        As for :func:`mrcontrol.closed_loop`.
    maxiter, popsize, seed : int, optional
        Options of :func:`scipy.optimize.differential_evolution`; ``seed``
        makes the result reproducible.
    step : float, optional
        Integration step of the batched simulation (s).
    **loop_options
        Passed to :func:`mrcontrol.loop_blocks`.

    Returns
    -------
    TuningResult

    Raises
    ------
    ValueError
        If a parameter name is not one of the controller's (the message lists
        them) or a bound is not ``low < high``.
    """
    if not bounds:
        raise ValueError("bounds must name at least one parameter")
    keys = {}
    for short, pair in bounds.items():
        key = f"{controller.name}_{short}"
        if key not in controller.params:
            available = [k[len(controller.name) + 1:] for k in controller.params]
            raise ValueError(
                f"bounds: {controller.name!r} has no parameter {short!r}; its parameters are "
                f"{', '.join(available) or 'none'}")
        low, high = (float(v) for v in pair)
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(f"bounds[{short!r}] must be (low, high) with low < high")
        keys[short] = key
    reference = simulate_batch(None, road, duration, params=params, step=step)
    baseline = {k: reference.rms(s)[0] for k, s in _SIGNALS.items()}

    def run(columns):
        columns = np.atleast_2d(columns)
        block_params = {keys[s]: columns[i] for i, s in enumerate(keys)}
        response = simulate_batch(controller, road, duration, damper=damper, params=params,
                                  block_params=block_params, step=step, **loop_options)
        return tuning_objective(response, baseline, weights, constrained)

    def objective(x):
        return run(x)[0]

    found = scipy.optimize.differential_evolution(
        objective, [tuple(map(float, b)) for b in bounds.values()], vectorized=True,
        updating="deferred", maxiter=maxiter, popsize=popsize, seed=seed, polish=False,
        tol=1e-3)
    best = np.atleast_1d(found.x)
    value, ratios = run(best[:, None])
    parameters = {s: float(best[i]) for i, s in enumerate(keys)}
    return TuningResult(parameters=parameters,
                        block_params={keys[s]: v for s, v in parameters.items()},
                        objective=float(value[0]),
                        ratios={k: float(v[0]) for k, v in ratios.items()}, optimizer=found)

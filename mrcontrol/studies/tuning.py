"""Tuning controller parameters with :mod:`scipy.optimize` on batched simulations.

The objective weighs metrics of the registry (:data:`mrcontrol.metrics.METRICS`),
by name, each normalised by the passive car on the same road::

    J = sum over weighted metrics m of w_m m / m_passive
        + penalty * sum(max(0, m / m_passive - 1)^2 over the constrained metrics)

so that ``J = sum(w)`` for the passive car, and a constrained metric that
gets worse than the passive car's is penalised. By default the weight is on
``"rms:a_p"`` (seat comfort) and ``"rms:suspension_travel"`` and
``"rms:tyre_force"`` are held to the passive car's. Two methods:

``"differential_evolution"``
    Every generation of :func:`scipy.optimize.differential_evolution` is
    one batched simulation (:func:`mrcontrol.simulate_batch`), one scenario
    per candidate: global, derivative-free.
``"gradient"``
    :func:`scipy.optimize.minimize` (SLSQP, within the bounds) with the
    exact gradient of ``J`` from :func:`mrcontrol.metric_gradient`
    (forward-mode autodiff through the JAX simulation, one tangent per
    parameter): local, each iteration about two simulations per parameter;
    every metric must be traceable (``"rms:<signal>"``, ``"peak:<signal>"``).

Robust tuning: with a list of roads, and ``draws`` of other parameters (a
Monte Carlo of the conditions the design will meet), ``J`` is the mean over
the scenarios of each scenario's ``J``, every metric normalised by the
passive car on that scenario (its road, and its draw of the car's
parameters); both methods optimise that mean, the gradient method by the
gradient of the mean over the batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
import scipy.optimize

from ..blocks.checks import real, real_array
from ..engine.batch import simulate_batch
from ..loop.closedloop import closed_loop
from ..metrics.registry import evaluate_metric, get_metric, traceable_metrics
from .progress import finish, progress_bar

__all__ = ["TuningResult", "tuning_objective", "tune", "DEFAULT_WEIGHTS", "TUNING_METHODS"]

#: Optimisers of :func:`tune`.
TUNING_METHODS = ("differential_evolution", "gradient")

#: Default objective weights by metric name: seat comfort only, with travel
#: and tyre load held to the passive car's by the default constraint.
DEFAULT_WEIGHTS = {"rms:a_p": 1.0}

#: Metrics held to the passive car's by default.
_CONSTRAINED = ("rms:suspension_travel", "rms:tyre_force")

# The gradient method (SLSQP) stops when an iteration changes the objective by
# less than this times the passive car's objective (the sum of the weights), or
# moves the scaled parameters (each bound's span is 1) by less than that. 1e-4
# of the passive car's objective is below what the fixed-step simulation
# resolves: halving the paper's 0.5 ms step moves the objective of its tuned
# fuzzy design by about 1e-4. Differential evolution stops on a population
# spread of 1e-3.
_FTOL = 1e-4


def _metrics(weights, constrained):
    """Checked weights and constrained names, and every metric they use by name."""
    weights = DEFAULT_WEIGHTS if weights is None else weights
    if not isinstance(weights, dict):
        raise TypeError(f"weights must be a dict {{metric name: weight}}, got {weights!r}")
    weights = {k: real(w, f"weights[{k!r}]", low=0.0) for k, w in weights.items()}
    if isinstance(constrained, str) or not isinstance(constrained, (list, tuple)) or \
            not all(isinstance(k, str) for k in constrained):
        raise TypeError(f"constrained must be a sequence of metric names, got {constrained!r}")
    used = {}
    for name in dict.fromkeys([*weights, *constrained]):
        try:
            used[name] = get_metric(name)
        except (TypeError, ValueError) as error:
            message = str(error).removeprefix("name: ")
            raise ValueError(f"weights or constrained: {message}") from None
    return weights, tuple(constrained), used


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
        Each weighted or constrained metric over the passive car's, by
        metric name, for the best candidate (from its simulation: the
        batched one, or the gradient method's last one there).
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


def tuning_objective(response, baseline, weights=None, constrained=_CONSTRAINED,
                     penalty=100.0):
    """Objective of :func:`tune` for each column of a batch.

    Parameters
    ----------
    response : control.TimeResponseData
        Batched (multi-trace) responses of the candidates.
    baseline : dict
        The passive car's value of every metric, by metric name: one value,
        or one per trace of ``response``.
    weights : dict, optional
        Weights by metric name of the registry (:data:`DEFAULT_WEIGHTS`).
    constrained : sequence of str, optional
        Metric names that must not exceed the passive car's (by default
        ``"rms:suspension_travel"`` and ``"rms:tyre_force"``).
    penalty : float, optional
        Weight of the squared constraint violation.

    Returns
    -------
    objective : numpy.ndarray, shape (N,)
    ratios : dict of numpy.ndarray
        Each metric over the baseline's, by metric name.

    Raises
    ------
    ValueError
        If a metric name is unknown (the message lists the registered ones)
        or the baseline lacks one or is not > 0.
    """
    weights, constrained, used = _metrics(weights, constrained)
    penalty = real(penalty, "penalty", low=0.0)
    keys = list(used)
    if not isinstance(baseline, dict):
        raise TypeError(f"baseline must be a dict {{metric: value of the passive car}}, got "
                        f"{baseline!r}")
    missing = [k for k in keys if k not in baseline]
    if missing:
        raise ValueError(f"baseline lacks the metric(s) {missing}")
    base = {k: real_array(baseline[k], f"baseline[{k!r}]", low=0.0, low_open=True)
            for k in keys}
    if not isinstance(response, control.TimeResponseData):
        raise TypeError("response must be a control.TimeResponseData, got "
                        f"{type(response).__name__}")
    ratios = {k: np.atleast_1d(evaluate_metric(response, k)) / base[k] for k in keys}
    objective = sum(w * ratios[k] for k, w in weights.items())
    for k in constrained:
        objective = objective + penalty * np.maximum(ratios[k] - 1.0, 0.0) ** 2
    return objective, ratios


def _keys(loop, bounds):
    keys = {}
    for short, pair in bounds.items():
        key = f"controller_{short}"
        if key not in loop.params and isinstance(short, str) and short in loop.params:
            key = short                       # a parameter key of any block of the loop
        if key not in loop.params:
            available = [k[len("controller_"):] for k in loop.params
                         if k.startswith("controller_")]
            raise ValueError(
                f"bounds: the controller has no parameter {short!r}; its parameters are "
                f"{', '.join(available) or 'none'} (or give a parameter key of the loop: "
                f"{', '.join(k for k in loop.params if not k.startswith('controller_'))})")
        try:
            low, high = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise TypeError(f"bounds[{short!r}] must be a pair (low, high)") from None
        if not (np.isfinite(low) and np.isfinite(high) and low < high):
            raise ValueError(f"bounds[{short!r}] must be (low, high) with low < high")
        keys[short] = (key, low, high)
    return keys


_OBJECTIVES = {}            # traced objectives by their constants (see _traced_objective)


def _traced_objective(weights, constrained, used, penalty, baseline):
    """The traced ``J`` of each scenario and its ratios, ``(value, ratios)``.

    The passive baselines are constants of the traced function, and
    :func:`metric_gradient` caches its compilation by that function: one
    function per set of constants lets a ``tune`` repeated on the same
    scenarios reuse the compiled gradient.
    """
    import jax.numpy as jnp

    # (the metrics by value, their functions included: one registered again
    # under its name with another function is another objective)
    key = (tuple(weights.items()), tuple(constrained), penalty, tuple(used.items()),
           tuple((k, np.shape(v), np.asarray(v, dtype=float).tobytes())
                 for k, v in baseline.items()))
    function = _OBJECTIVES.get(key)
    if function is not None:
        return function

    def function(response):
        # each scenario's ratios to the passive car on that scenario
        ratios = {k: m.traced(response.outputs) / jnp.asarray(baseline[k])[response.scenario]
                  for k, m in used.items()}
        value = sum(w * ratios[k] for k, w in weights.items())
        for k in constrained:
            value = value + penalty * jnp.maximum(ratios[k] - 1.0, 0.0) ** 2
        return value, ratios

    if len(_OBJECTIVES) >= 16:
        del _OBJECTIVES[next(iter(_OBJECTIVES))]
    _OBJECTIVES[key] = function
    return function


def _gradient_search(loop, keys, scenarios, duration, baseline, objective, step, maxiter,
                     callback):
    """SLSQP on the scaled parameters with gradients from :func:`metric_gradient`.

    Returns the optimiser's result and ``(objective, ratios)`` at its ``x``
    as computed by the gradient there (``None`` if ``x`` was not evaluated).
    """
    from ..analysis.gradient import metric_gradient

    roads, draws = scenarios
    weights, constrained, used, penalty = objective
    objective_of = _traced_objective(weights, constrained, used, penalty, baseline)

    spans = {s: high - low for s, (_, low, high) in keys.items()}
    scale = sum(weights.values()) or 1.0        # the passive car's objective
    evaluated = {}      # z -> (objective, ratios): the result's, without another simulation

    def fun(z):
        params = {keys[s][0]: keys[s][1] + spans[s] * z[i] for i, s in enumerate(keys)}
        value, grad, ratios = metric_gradient(loop, roads, duration, metric=objective_of,
                                              params=params, draws=draws, step=step,
                                              return_value=True, has_aux=True)
        evaluated[tuple(z)] = value, ratios
        return value / scale, np.array([grad[keys[s][0]] * spans[s] for s in keys]) / scale

    # SLSQP's quasi-Newton steps suit a few bounded parameters (about 11
    # gradients on the paper's fuzzy scales, benchmarks/bench_tune.py). Its
    # ftol is absolute (on the objective and on the step) and its first step is
    # the negative gradient, so it minimises J over the passive car's J.
    found = scipy.optimize.minimize(fun, np.full(len(keys), 0.5), jac=True, method="SLSQP",
                                    bounds=[(0.0, 1.0)] * len(keys),
                                    options={"maxiter": maxiter, "ftol": _FTOL},
                                    callback=callback)
    found.fun, found.jac = found.fun * scale, found.jac * scale      # in J's units
    return found, evaluated.get(tuple(found.x))


def _scenarios(road, draws, loop):
    """The roads (one, or a list), the checked draws and the scenario count."""
    roads = list(road) if isinstance(road, (list, tuple)) else road
    if isinstance(roads, list) and not roads:
        raise ValueError("road must be a road or a non-empty list of roads")
    draws = {} if draws is None else draws
    if not isinstance(draws, dict):
        raise TypeError(f"draws must be a dict {{parameter key: values per scenario}}, got "
                        f"{draws!r}")
    checked, sizes = {}, set()
    for key, values in draws.items():
        if key not in loop.params:
            raise ValueError(f"draws: the loop has no parameter {key!r}; its parameters are "
                             f"{', '.join(loop.params)}")
        values = real_array(values, f"draws[{key!r}]")
        if values.ndim != 1 or values.size == 0:
            raise ValueError(f"draws[{key!r}] must be a 1-D array of values, one per "
                             f"scenario, got shape {values.shape}")
        checked[key] = values
        sizes.add(values.size)
    if isinstance(roads, list):
        sizes.add(len(roads))
    if len(sizes) > 1:
        raise ValueError(f"road and draws must give one value per scenario, got "
                         f"{sorted(sizes)} scenarios")
    return roads, checked, sizes.pop() if sizes else 1


def tune(controller, bounds, road, duration, *, weights=None,
         constrained=_CONSTRAINED, damper=None, car=None,
         method="differential_evolution", maxiter=15, popsize=8, seed=0, step=None,
         penalty=100.0, engine=None, progress=None, draws=None, **loop_options):
    """Optimise a controller's parameters on a road, or on average over many.

    Parameters
    ----------
    controller : control.NonlinearIOSystem
        Controller block whose python-control parameters are tuned (e.g.
        :func:`mrcontrol.skyhook` has ``c_sky``); in the loop its keys are
        ``controller_<name>``.
    bounds : dict
        ``{name: (low, high)}``: a short name of the controller's parameter
        (``{"c_sky": (500, 10000)}`` is ``controller_c_sky``), or any
        python-control parameter key of the loop (``"plant_c_s"``, or a
        block of the user's own).
    road : Road or list of Road
        Road to tune on, or one road per scenario: the objective is then the
        mean over the scenarios (each normalised by the passive car on it).
    duration : float
        Simulated time (s).
    weights : dict, optional
        Objective weights by metric name (see :func:`tuning_objective`),
        ``{"rms:a_p": 1.0}`` by default.
    constrained : sequence of str, optional
        Metric names held to the passive car's (``"rms:suspension_travel"``
        and ``"rms:tyre_force"`` by default).
    damper : optional
        As for :func:`mrcontrol.closed_loop`.
    car : QuarterCarParams, optional
        Plant parameters of the loop (``params`` of
        :func:`mrcontrol.closed_loop`).
    method : {"differential_evolution", "gradient"}, optional
        Global evolution on batched simulations (default), or SLSQP with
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
        on an interactive terminal only (needs tqdm). A search that stops
        early (converged) fills the bar.
    draws : dict, optional
        Values per scenario of parameters of the loop that are not tuned
        (``{"plant_m_s": masses}``): one per road of a list, or any number on
        one road. Plant parameters apply to the passive car of the
        normalisation as well.
    **loop_options
        Passed to :func:`mrcontrol.closed_loop`.

    Returns
    -------
    TuningResult

    Raises
    ------
    ValueError
        If a parameter name is not one of the controller's (the message lists
        them), a bound is not ``low < high``, a metric name is unknown (the
        message lists the registered ones) or, for ``method="gradient"``, not
        traceable, the method is unknown, or the roads and draws do not give
        one value per scenario.
    """
    if not bounds:
        raise ValueError("bounds must name at least one parameter")
    if method not in TUNING_METHODS:
        raise ValueError(f"method must be one of {', '.join(TUNING_METHODS)}, got {method!r}")
    checked = _metrics(weights, constrained)          # (weights, constrained, used)
    used = checked[2]
    penalty = real(penalty, "penalty", low=0.0)
    untraceable = [k for k, m in used.items() if not m.traceable]
    if method == "gradient" and untraceable:
        raise ValueError(f"weights or constrained: method='gradient' needs metrics JAX can "
                         f"trace ({', '.join(traceable_metrics())}), got {untraceable}")
    loop = closed_loop(controller, damper=damper, car=car, **loop_options)
    keys = _keys(loop, bounds)
    roads, draws, count = _scenarios(road, draws, loop)
    tuned = sorted(k for k, _, _ in keys.values() if k in draws)
    if tuned:
        raise ValueError(f"draws: {tuned} are tuned (in bounds); a parameter is either "
                         "tuned or drawn")
    outputs = list(dict.fromkeys(s for m in used.values() for s in m.signals)) or None
    passive = closed_loop(None, car=car)
    reference = simulate_batch(passive, roads, duration, step=step, outputs=outputs,
                               engine=engine,
                               params={k: v for k, v in draws.items() if k in passive.params}
                               or None)
    baseline = {k: np.broadcast_to(np.atleast_1d(evaluate_metric(reference, k)), (count,))
                for k in used}

    def run(columns):
        # every candidate on every scenario, candidate by candidate
        columns = np.atleast_2d(columns)
        candidates = columns.shape[1]
        values = {keys[s][0]: np.repeat(columns[i], count) for i, s in enumerate(keys)}
        values.update({k: np.tile(v, candidates) for k, v in draws.items()})
        response = simulate_batch(
            loop, roads * candidates if isinstance(roads, list) else roads, duration,
            params=values, step=step, outputs=outputs, engine=engine)
        objective, ratios = tuning_objective(
            response, {k: np.tile(v, candidates) for k, v in baseline.items()}, weights,
            constrained, penalty)
        return (objective.reshape(candidates, count).mean(axis=1),
                {k: v.reshape(candidates, count).mean(axis=1) for k, v in ratios.items()})

    bar = progress_bar(progress, maxiter, unit="iteration", desc=f"tune ({method})")

    def advance(*_args, **_kwargs):
        bar.update(1)

    known = None            # the best candidate's objective and ratios, if computed
    if method == "gradient":
        found, known = _gradient_search(
            loop, keys, (roads, draws or None), duration, baseline,
            (*checked, penalty), step, maxiter, advance)
        best = np.array([keys[s][1] + (keys[s][2] - keys[s][1]) * found.x[i]
                         for i, s in enumerate(keys)])
    else:
        found = scipy.optimize.differential_evolution(
            lambda x: run(x)[0], [(low, high) for _, low, high in keys.values()],
            vectorized=True, updating="deferred", maxiter=maxiter, popsize=popsize,
            seed=seed, polish=False, tol=1e-3, callback=advance)
        best = np.atleast_1d(found.x)
    finish(bar)
    if known is None:
        value, ratios = run(best[:, None])
        known = float(value[0]), {k: float(v[0]) for k, v in ratios.items()}
    parameters = {s: float(best[i]) for i, s in enumerate(keys)}
    return TuningResult(parameters=parameters,
                        block_params={keys[s][0]: v for s, v in parameters.items()},
                        objective=known[0], ratios=known[1], optimizer=found)

"""The clairvoyant semi-active optimum: the best current trajectory on a road known in advance.

:func:`optimal_current` finds the coil current ``i(t)``, held over each
``sample_time`` and within ``[0, i_max]``, that minimises a metric of the
open loop with a current input (:func:`mrcontrol.mr_quarter_car`). No
controller without road preview can beat it on that road (to the
optimiser's tolerance: the problem is not convex, so it is the best local
optimum reached from several starts), which makes it the other end of the
scale from the passive car.

The method: box-constrained L-BFGS-B (:func:`scipy.optimize.minimize`) on
reverse-mode gradients through the JAX engine's compiled fixed-step
simulation (:func:`mrcontrol.engine.backends.jax_function`), the current
entering as the sampled input ``i_cmd``. The metric is one of
:mod:`mrcontrol.analysis.objectives` (``"a_w"``, ``"rms:<signal>"``,
``"peak:<signal>"``, ``"tyre_load_ratio"``, ...), constraints are quadratic
penalties on their relative excess. It runs from several starts (0 A,
``i_max``, and the currents of :func:`mrcontrol.skyhook` and the paper's
fuzzy controller on the same road, plus any given), optimises from the best
``optimise_starts`` of them, and never returns worse than its best start.

Beside the optimum the result carries the active lower bound
(:func:`mrcontrol.analysis.active_bound`) of the same metric, with the
suspension travel and tyre load limited to the optimum's own levels (or to
the given constraints).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.optimize

from ..blocks.checks import flag, integer, mapping, positive, real, real_array
from ..blocks.declaration import block_info
from ..controllers.paper_fuzzy import fuzzy_controller
from ..controllers.semiactive import skyhook
from ..engine.graph import system_graph
from ..engine.prepare import prepare, problems
from ..engine.simulation import simulate
from ..loop.closedloop import closed_loop
from ..model.params import QuarterCarParams
from ..roads.profiles import check_road
from .bound import active_bound, check_constraints, check_divides, held_signal
from .objectives import _CurrentProblem, objective_metric

__all__ = ["OptimalCurrent", "optimal_current", "current_trajectory"]

#: Signals the active bound limits to the semi-active optimum's own levels.
_BOUND_LIMITS = ("suspension_travel", "tyre_load_ratio")


@dataclass
class OptimalCurrent:
    """The result of :func:`optimal_current`.

    Attributes
    ----------
    time : numpy.ndarray, shape (n,)
        Start of each hold period (s).
    current : numpy.ndarray, shape (n,)
        The optimal current command (A), held over each period.
    response : control.TimeResponseData
        The open loop's response to the road and the optimal current.
    metric : float
        The metric at the optimum.
    metric_name : str
        The metric's registry name.
    passive : float
        The metric of the passive car (no MR damper, ``c_s`` only).
    active_bound : ActiveBound or None
        The active lower bound (``None`` for a metric that is not quadratic
        or with ``active=False``).
    starts : dict
        ``{start name: metric}`` of every start (its current trajectory in
        the open loop).
    constraints : dict
        ``{name: {"limit": float, "value": float}}`` at the optimum.
    history : pandas.DataFrame
        Convergence: one row per L-BFGS-B iteration (``start``,
        ``iteration``, ``objective``, ``metric``, ``seconds``).
    start : str
        The start the optimum was reached from.
    message : str
        L-BFGS-B's last message.
    seconds : float
        Wall time (s) of the whole call.
    """

    time: np.ndarray
    current: np.ndarray
    response: control.TimeResponseData
    metric: float
    metric_name: str
    passive: float
    active_bound: object = None
    starts: dict = field(default_factory=dict)
    constraints: dict = field(default_factory=dict)
    history: object = None
    start: str = ""
    message: str = ""
    seconds: float = 0.0

    def plot(self, ax=None, figsize=(9.0, 3.5)):
        """The current against time and the metric against the passive car and the starts.

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Where to draw; a new figure by default.
        figsize : (float, float), optional
            Size of a new figure (in).

        Returns
        -------
        numpy.ndarray of matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(1, 2, figsize=figsize, width_ratios=(2, 1),
                                 layout="constrained")
        ax = np.asarray(ax)
        ax[0].step(self.time, self.current, where="post", color="k", lw=1.0)
        ax[0].set(xlabel="time (s)", ylabel="current (A)", title="optimal current")
        names = ["passive", *self.starts, "optimum"]
        values = [self.passive, *self.starts.values(), self.metric]
        if self.active_bound is not None:
            names.append("active bound")
            values.append(self.active_bound.value)
        colors = (["0.6"] * (1 + len(self.starts)) + ["k", "C3"])[:len(names)]
        ax[1].barh(names, values, color=colors)
        ax[1].invert_yaxis()
        ax[1].set(xlabel=self.metric_name, title="metric")
        return ax


def current_trajectory(response, sample_time):
    """The current of a response held per period: the mean of its ``i`` samples in each.

    Parameters
    ----------
    response : control.TimeResponseData
        A response with output ``i`` (A), uniformly sampled from ``t = 0``.
    sample_time : float
        Hold period (s), a multiple of the response's sample period.

    Returns
    -------
    numpy.ndarray
        One current per period of the response's duration.

    Raises
    ------
    TypeError
        If ``response`` is not a ``control.TimeResponseData``.
    ValueError
        If it has no output ``i``, fewer than two samples, a non-uniform
        time or a current that is not finite, or if ``sample_time`` is not
        > 0, does not divide its duration or is not a multiple of its
        sample period.
    """
    if not isinstance(response, control.TimeResponseData):
        raise TypeError(f"response must be a control.TimeResponseData with output 'i' (A), "
                        f"got {type(response).__name__}")
    labels = list(response.output_labels or ())
    if "i" not in labels:
        raise ValueError(f"response has no output 'i' (the current), its outputs are "
                         f"{', '.join(map(str, labels)) or 'none'}")
    t = real_array(response.time, "response.time")
    outputs = np.asarray(response.y)
    if t.ndim != 1 or t.size < 2 or outputs.shape != (len(labels), t.size):
        raise ValueError(f"response must hold one trace of at least two samples, got time "
                         f"shape {t.shape} and outputs shape {outputs.shape}")
    steps = np.diff(t)
    if not (steps[0] > 0 and np.allclose(steps, steps[0], rtol=1e-6, atol=0.0)):
        raise ValueError("response must be uniformly sampled in increasing time")
    i = real_array(outputs[labels.index("i")], "response's current 'i'")
    n = check_divides(t[-1] - t[0], positive(sample_time, "sample_time"))
    per = check_divides(sample_time, t[1] - t[0], "the response's sample period")
    return i[:n * per].reshape(n, per).mean(axis=1)


def _i_max(system):
    """The largest current of the system's driver (its block key), 2 A if it has none."""
    for leaf in system_graph(system).leaves:
        info = block_info(leaf.block)
        if info is not None and isinstance(info.key, tuple) and info.key[:1] == ("driver",):
            return float(info.key[1])
    return 2.0


def _car(system):
    """The plant parameters of the system (its ``plant_*`` parameters)."""
    names = QuarterCarParams.__dataclass_fields__
    values = {k.removeprefix("plant_"): v for k, v in system.params.items()
              if k.startswith("plant_") and k.removeprefix("plant_") in names}
    return QuarterCarParams.coerce(values or None, "system")


def _check_system(system):
    if not isinstance(system, control.InputOutputSystem):
        raise TypeError(f"system must be a python-control system with inputs x_r and i_cmd "
                        f"(mrcontrol.mr_quarter_car()), got {type(system).__name__}")
    missing = [s for s in ("x_r", "i_cmd") if s not in system.input_labels]
    if missing:
        raise ValueError(f"system: it has no input {' or '.join(missing)}; optimal_current "
                         "needs the open loop with a current input (mrcontrol.mr_quarter_car"
                         f"()), its inputs are {', '.join(system.input_labels)}")
    if "i" not in system.output_labels:
        raise ValueError("system: it has no output 'i' (the current)")
    unsupported = system_graph(system).unsupported()
    if unsupported:
        raise ValueError(f"system: block(s) {', '.join(map(repr, unsupported))} cannot run on "
                         "the JAX engine, which the gradients need")


def _check_bounds(bounds, i_max):
    if bounds is None:
        return 0.0, i_max
    if isinstance(bounds, (str, bytes)) or not hasattr(bounds, "__len__") or len(bounds) != 2:
        raise TypeError(f"bounds must be (low, high) in A, got {bounds!r}")
    low, high = real(bounds[0], "bounds[0]"), real(bounds[1], "bounds[1]")
    if not 0.0 <= low < high <= i_max:
        raise ValueError(f"bounds must have low < high within the damper's range [0, "
                         f"{i_max:g}] A, got {bounds!r}")
    return low, high


def _starts(given, defaults, n, low, high, loops):
    """``{name: current array}`` of the starts (given ones checked, defaults built lazily)."""
    out = {}
    if defaults:
        out["0 A"] = np.full(n, low)
        out[f"{high:g} A"] = np.full(n, high)
        out.update(loops)
    for name, value in mapping(given or {}, "starts").items():
        if isinstance(value, control.InputOutputSystem):
            out[str(name)] = value
            continue
        arr = real_array(value, f"starts[{name!r}]")
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ValueError(f"starts[{name!r}] must hold one current per sample_time ({n} "
                             f"values) or be one number, got shape {arr.shape}")
        out[str(name)] = arr
    return out


def _setup(system, road, duration, terms, n, sample_time, dt, step, solver):
    """The engine's problem of the open loop, the current's input column and hold indices."""
    labels = list(system.output_labels)
    spec = prepare(system, road, duration, inputs={"i_cmd": 0.0}, dt=dt, step=step,
                   engine="jax", solver=solver)
    spec["rows"] = tuple(labels.index(t.signal) for t in terms)
    (_, _, problem), = problems(spec)
    held = held_signal(np.zeros(n), sample_time)
    return (spec, problem, spec["labels"].index("i_cmd"),
            held.index(problem.grid.stage_times(spec["solver"].nodes)),
            held.index(problem.grid.time))


def optimal_current(system, road, duration, *, metric="a_w", sample_time=1e-3,
                    constraints=None, starts=None, default_starts=True, bounds=None, dt=1e-3,
                    step=None, maxiter=150, tol=1e-7, optimise_starts=1, penalty=1e3,
                    active=True, solver=None, damper=None):
    """The current trajectory that minimises a metric on a road known in advance.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        The open loop with a current input: inputs ``x_r`` and ``i_cmd``,
        output ``i`` (:func:`mrcontrol.mr_quarter_car`), every block on JAX.
    road : Road or callable
        The road.
    duration : float
        Simulated time (s), a whole number of ``sample_time``.
    metric : str, optional
        A differentiable metric of the registry (default ``"a_w"``, the
        Wk-weighted seat acceleration; see :mod:`mrcontrol.analysis.objectives`).
    sample_time : float, optional
        Hold period of the current (s), a whole multiple of ``dt``; default
        1 ms (4,000 values on a 4 s road).
    constraints : dict, optional
        ``{metric: limit}``, each limit a number in the metric's unit or
        ``"passive"`` (no worse than the passive car), e.g.
        ``{"suspension_travel": "passive", "tyre_load_ratio": "passive"}``
        (``"suspension_travel"`` is ``"rms:suspension_travel"``); quadratic
        penalties ``penalty * max(0, value / limit - 1)^2``.
    starts : dict, optional
        More starts: ``{name: currents}`` (one per period, or one number) or
        ``{name: controller block}`` (its current in
        :func:`mrcontrol.closed_loop` on the same road and car).
    default_starts : bool, optional
        Also start from 0 A, the upper bound, :func:`mrcontrol.skyhook` and
        :func:`mrcontrol.fuzzy_controller` (default ``True``).
    bounds : (float, float), optional
        Current range (A) within the damper's ``[0, i_max]`` (default).
    dt, step : float, optional
        Output period and integration step (s), as for
        :func:`mrcontrol.simulate`.
    maxiter : int, optional
        L-BFGS-B iterations per optimised start (default 150).
    tol : float, optional
        L-BFGS-B stops when an iteration lowers the (normalised) objective by
        less than this fraction (default 1e-7).
    optimise_starts : int, optional
        How many of the best starts L-BFGS-B runs from (default 1).
    penalty : float, optional
        Weight of the constraints' penalties (default 1000).
    active : bool, optional
        Also compute the active lower bound (default ``True``).
    solver : str, optional
        Fixed-step scheme, as for :func:`mrcontrol.simulate`.
    damper : DamperModel, optional
        The damper of the controllers' closed loops that give the starts
        (:func:`mrcontrol.closed_loop`); give the one ``system`` was built
        with (default: the Choi model, as :func:`mrcontrol.mr_quarter_car`).

    Returns
    -------
    OptimalCurrent

    Raises
    ------
    ValueError
        Before any compilation: a metric not in the registry or not
        differentiable, a system without a current input, bounds outside
        the damper's range, a ``sample_time`` that does not divide the
        duration or is not a multiple of ``dt``; the message names the
        argument.
    TypeError
        If an argument has the wrong type.

    Examples
    --------
    The paper's step, 4,000 current values (about a minute)::

        best = mrcontrol.optimal_current(mrcontrol.mr_quarter_car(), mrcontrol.paper_step(),
                                         4.0)
        best.metric, best.active_bound.value, best.starts
        best.plot()
    """
    began = _time.perf_counter()
    _check_system(system)
    road = check_road(road, "road")
    duration = positive(duration, "duration")
    dt = positive(dt, "dt")
    sample_time = positive(sample_time, "sample_time")
    n = check_divides(duration, sample_time)
    ratio = sample_time / dt
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise ValueError(f"sample_time must be a whole multiple of dt ({dt!r} s), got "
                         f"{sample_time!r} s")
    i_max = _i_max(system)
    low, high = _check_bounds(bounds, i_max)
    maxiter = integer(maxiter, "maxiter", low=1)
    tol = positive(tol, "tol")
    optimise_starts = integer(optimise_starts, "optimise_starts", low=1)
    penalty = real(penalty, "penalty", low=0.0)
    default_starts = flag(default_starts, "default_starts")
    active = flag(active, "active")
    labels = list(system.output_labels)
    car = _car(system)
    n_samples = check_divides(duration, dt, "dt") + 1
    options = {"labels": labels, "params": system.params, "car": car}
    constraints = check_constraints(constraints)
    terms = [objective_metric(metric, dt, n_samples, **options)]
    terms += [objective_metric(k, dt, n_samples, argument=f"constraints[{k!r}]", **options)
              for k in constraints]
    if not _starts(starts, False, n, low, high, {}) and not default_starts:
        raise ValueError("starts: no start to optimise from; give starts= or leave "
                         "default_starts=True")
    # -- checks done: simulate and compile from here on
    spec, problem, column, idx_stage, idx_sample = _setup(
        system, road, duration, terms, n, sample_time, dt, step, solver)
    passive_response = simulate(closed_loop(None, car=car), road, duration, dt=dt)
    passive_labels = list(passive_response.output_labels)
    passive = [float(t(np.asarray(passive_response.outputs[passive_labels.index(t.signal)])))
               for t in terms]
    limits = np.array([passive[k + 1] if v == "passive" else v
                       for k, v in enumerate(constraints.values())], dtype=float)
    for key, limit in zip(constraints, limits):
        if not limit > 0:
            raise ValueError(f"constraints[{key!r}]: the passive car's value on this road is "
                             f"{limit!r} (the road does not excite it within the duration); "
                             "give a positive limit or a longer duration")
    loops = {}
    if default_starts:
        loops = {"skyhook": skyhook(), "fuzzy": fuzzy_controller()}
    candidates = _starts(starts, default_starts, n, low, high, loops)
    for name, value in list(candidates.items()):
        if isinstance(value, control.InputOutputSystem):
            loop = simulate(closed_loop(value, damper, car), road, duration, dt=dt)
            candidates[name] = current_trajectory(loop, sample_time)
        candidates[name] = np.clip(candidates[name], low, high)

    problem = _CurrentProblem(spec, problem, terms, idx_stage, idx_sample, column, n_samples,
                              passive[0], limits, penalty)
    history = []
    evaluate, objective_of, values_fn = problem.evaluate, problem.objective_of, problem.values
    start_values = {name: values_fn(c) for name, c in candidates.items()}
    ranked = sorted(candidates, key=lambda s: objective_of(start_values[s]))
    best_name, best_theta = ranked[0], candidates[ranked[0]]
    best_obj = objective_of(start_values[best_name])
    message = "no optimisation"
    for name in ranked[:optimise_starts]:
        record = []

        def fun(theta, record=record):
            obj, grad, vals = evaluate(theta)
            record.append((obj, vals[0]))
            return obj, grad

        def callback(theta, name=name, record=record):
            history.append({"start": name, "iteration": len(history), "objective":
                            record[-1][0], "metric": record[-1][1],
                            "seconds": _time.perf_counter() - began})

        result = scipy.optimize.minimize(
            fun, candidates[name], jac=True, method="L-BFGS-B", bounds=[(low, high)] * n,
            callback=callback, options={"maxiter": maxiter, "maxcor": 20, "ftol": tol,
                                        "gtol": 1e-12})
        theta = np.clip(result.x, low, high)
        obj = objective_of(values_fn(theta))
        message = str(result.message)
        if obj < best_obj:
            best_name, best_theta, best_obj = name, theta, obj
    return _result(system, road, duration, dt, step, solver, sample_time, best_theta,
                   best_name, terms, constraints, limits, passive, start_values, history,
                   message, active, car, began)


def _result(system, road, duration, dt, step, solver, sample_time, theta, start, terms,
            constraints, limits, passive, start_values, history, message, active, car,
            began):
    """The :class:`OptimalCurrent` of the best trajectory (its response and active bound)."""
    import pandas as pd

    response = simulate(system, road, duration, dt=dt, step=step, solver=solver,
                        inputs={"i_cmd": held_signal(theta, sample_time)})
    labels = list(response.output_labels)
    values = [float(t(np.asarray(response.outputs[labels.index(t.signal)]))) for t in terms]
    reached = {k: {"limit": float(c), "value": v}
               for k, c, v in zip(constraints, limits, values[1:])}
    bound = None
    if active and all(t.quadratic for t in terms):
        limits_bound = {k: float(c) for k, c in zip(constraints, limits)}
        named = {objective_metric(k, dt, 2).name for k in limits_bound}
        for key in _BOUND_LIMITS:
            if objective_metric(key, dt, 2).name not in named:
                signal = objective_metric(key, dt, 2, car=car)
                limits_bound[key] = float(signal(np.asarray(
                    response.outputs[labels.index(signal.signal)])))
        # a level of 0 cannot be a limit; leaving it out only lowers the bound
        limits_bound = {k: c for k, c in limits_bound.items() if c > 0}
        bound = active_bound(road, duration, car=car, metric=terms[0].name, sample_time=dt,
                             constraints=limits_bound)
    columns = ["start", "iteration", "objective", "metric", "seconds"]
    return OptimalCurrent(
        time=np.arange(theta.size) * sample_time, current=np.asarray(theta, dtype=float),
        response=response, metric=values[0], metric_name=terms[0].name, passive=passive[0],
        active_bound=bound, starts={k: float(v[0]) for k, v in start_values.items()},
        constraints=reached, history=pd.DataFrame(history, columns=columns), start=start,
        message=message, seconds=_time.perf_counter() - began)

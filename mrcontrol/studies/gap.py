"""How far each controller is from the best any semi-active damper could do on a road.

:func:`controller_gap` simulates each controller on each road, finds the
clairvoyant semi-active optimum there (:func:`mrcontrol.optimal_current`,
started from every controller's own current as well, so the optimum is
never worse than a controller's current replayed in open loop) and the
active lower bound, and tabulates each controller's share of the achievable
improvement::

    share = (passive - controller) / (passive - optimum)

1 is the optimum, 0 the passive car, a negative share is worse than
passive. A share above 1 can happen: a start is a controller's current
averaged over each hold period and replayed in open loop, which can do
worse than the controller in closed loop.
"""

from __future__ import annotations

import control
import numpy as np

from ..analysis.objectives import objective_metric
from ..analysis.optimal import current_trajectory, optimal_current
from ..blocks.checks import choice, flag, integer, mapping, positive, sequence
from ..controllers.registry import CONTROLLERS, make_controller
from ..engine.simulation import simulate
from ..loop.closedloop import closed_loop, mr_quarter_car
from ..model.params import QuarterCarParams
from ..roads.iso8608 import ISO8608_CLASSES, iso8608_road
from ..roads.profiles import bump, check_road, step

__all__ = ["controller_gap", "gap_roads", "GAP_COLUMNS"]

#: Columns of :func:`controller_gap`'s table.
GAP_COLUMNS = ("road", "controller", "metric", "value", "passive", "optimum", "active_bound",
               "share", "optimum_start")


def gap_roads(duration=4.0, *, classes=("A", "B", "C", "D", "E"), speeds=(10.0, 20.0), seed=0):
    """The default roads of :func:`controller_gap`, by name.

    The paper's step (0.1 m at 0.5 s) and bump (0.1 m high, 2 m long at
    10 m/s from 0.5 s), and one ISO 8608 road of each class at each speed,
    ``speed * duration`` long (seed ``seed``).

    Parameters
    ----------
    duration : float, optional
        Simulated time (s), which sets the random roads' length.
    classes : sequence of str, optional
        ISO 8608 classes, each one of ``"A"`` to ``"H"`` (default A-E).
    speeds : sequence of float, optional
        Speeds (m/s), each > 0; default 10 and 20.
    seed : int, optional
        Seed of the random roads, >= 0.

    Returns
    -------
    dict
        ``{name: Road}``.

    Raises
    ------
    ValueError, TypeError
        For a duration or speed that is not > 0, a class that is not an
        ISO 8608 class or a seed that is not an int >= 0; the message names
        the argument.
    """
    duration = positive(duration, "duration")
    classes = [choice(c, f"classes[{k}]", tuple(ISO8608_CLASSES))
               for k, c in enumerate(sequence(classes, "classes"))]
    speeds = [positive(v, f"speeds[{k}]") for k, v in enumerate(sequence(speeds, "speeds"))]
    seed = integer(seed, "seed", low=0)
    roads = {"step": step(0.1, 0.5), "bump": bump(0.1, 2.0, 10.0, 0.5)}
    for speed in speeds:
        for road_class in classes:
            roads[f"ISO {road_class} {speed:g} m/s"] = iso8608_road(
                road_class, speed, max(speed * duration, 1.0), seed=seed)
    return roads


def _controllers(controllers):
    if isinstance(controllers, str):
        controllers = [controllers]
    if isinstance(controllers, dict):
        named = mapping(controllers, "controllers")
    else:
        named = {str(c): c for c in sequence(controllers, "controllers")}
    if not named:
        raise ValueError("controllers is empty; give at least one controller name or block")
    out = {}
    for name, value in named.items():
        if isinstance(value, str):
            value = make_controller(value, argument=f"controllers[{name!r}]")
        if not isinstance(value, control.InputOutputSystem):
            raise TypeError(f"controllers[{name!r}] must be a controller name (one of "
                            f"{', '.join(CONTROLLERS)}) or a controller block, got "
                            f"{type(value).__name__}")
        out[str(name)] = value
    return out


def controller_gap(controllers, roads=None, duration=4.0, *, metric="a_w", sample_time=1e-2,
                   car=None, damper=None, dt=1e-3, maxiter=60, active=True, **options):
    """Each controller's metric against the passive car, the semi-active optimum and the bound.

    Parameters
    ----------
    controllers : str, sequence or dict
        Controller names of :data:`mrcontrol.CONTROLLERS` or a dict
        ``{name: controller block or name}``.
    roads : dict, optional
        ``{name: Road}``; default :func:`gap_roads` ``(duration)`` (the
        paper's step and bump, ISO 8608 A-E at 10 and 20 m/s).
    duration : float, optional
        Simulated time (s) on every road (default 4).
    metric : str, optional
        A differentiable metric (default ``"a_w"``).
    sample_time : float, optional
        Hold period of the optimal current (s), default 10 ms.
    car : QuarterCarParams or dict, optional
        The car; the paper's by default.
    damper : DamperModel, optional
        The MR damper of every loop and of the optimum (the Choi model by
        default).
    dt : float, optional
        Output period (s).
    maxiter : int, optional
        L-BFGS-B iterations of each optimum (default 60).
    active : bool, optional
        Also compute the active bound (default ``True``).
    **options
        Passed to :func:`mrcontrol.optimal_current` (``constraints``,
        ``optimise_starts``, ``penalty``, ...).

    Returns
    -------
    pandas.DataFrame
        One row per road and controller, columns :data:`GAP_COLUMNS`:
        ``value`` (the controller's metric), ``passive``, ``optimum``,
        ``active_bound`` (``nan`` without one), ``share`` and
        ``optimum_start`` (the start the optimum came from). The frame's
        ``attrs["optima"]`` holds each road's :class:`OptimalCurrent`.

    Raises
    ------
    ValueError, TypeError
        For an unknown controller or metric, or bad options, before any
        simulation.
    """
    import pandas as pd

    named = _controllers(controllers)
    duration = positive(duration, "duration")
    active = flag(active, "active")
    roads = gap_roads(duration) if roads is None else {
        str(k): check_road(r, f"roads[{k!r}]") for k, r in mapping(roads, "roads").items()}
    if not roads:
        raise ValueError("roads is empty; give at least one road")
    car = QuarterCarParams.coerce(car, "car")
    n_samples = int(round(duration / positive(dt, "dt"))) + 1
    measure = objective_metric(metric, dt, n_samples, car=car)
    system = mr_quarter_car(damper, car=car)
    loops = {name: closed_loop(block, damper, car) for name, block in named.items()}
    rows, optima = [], {}
    for road_name, road in roads.items():
        values, starts = {}, {}
        for name, loop in loops.items():
            response = simulate(loop, road, duration, dt=dt)
            labels = list(response.output_labels)
            values[name] = float(measure(np.asarray(response.outputs[labels.index(
                measure.signal)])))
            # each controller's current starts the optimum (as optimal_current would
            # take it from simulating the same loop again)
            starts[name] = current_trajectory(response, sample_time)
        best = optimal_current(system, road, duration, metric=metric, sample_time=sample_time,
                               dt=dt, maxiter=maxiter, active=active, starts=starts,
                               damper=damper, **options)
        optima[road_name] = best
        bound = best.active_bound.value if best.active_bound is not None else np.nan
        gain = best.passive - best.metric
        for name, value in values.items():
            rows.append({"road": road_name, "controller": name, "metric": best.metric_name,
                         "value": value, "passive": best.passive, "optimum": best.metric,
                         "active_bound": bound,
                         "share": (best.passive - value) / gain if gain > 0 else np.nan,
                         "optimum_start": best.start})
    frame = pd.DataFrame(rows, columns=list(GAP_COLUMNS))
    frame.attrs["optima"] = optima
    return frame

"""The tables of comparisons: changes against a zero baseline, scenarios and tidy frames.

:func:`mrcontrol.compare` (one road) and :func:`mrcontrol.compare_on_roads`
(a grid of ISO 8608 roads) give tidy tables of one layout: one row per
controller and scenario, the columns :data:`SCENARIO_COLUMNS`, then one
column per metric named as in the metric registry (``"rms:a_p"``), with
the SI units in ``frame.attrs["units"]`` (the list of metric columns in
``frame.attrs["metrics"]``). A column that does not apply to a road is
missing data: ``road_class`` ``None`` for a road that is not ISO 8608,
``speed`` ``nan`` for one that is not driven at a speed, ``seed`` ``<NA>``
for one that is not random.
"""

from __future__ import annotations

import math

import numpy as np

from ..blocks.checks import integer, positive
from ..metrics.basic import PerformanceTable, improvement_percent
from ..metrics.registry import get_metric
from ..roads.profiles import check_road
from .builders import ROAD_KINDS, build_road, check_road_options, road_description
from .parts import normalise_roads

__all__ = ["SCENARIO_COLUMNS", "described_road", "road_scenario", "tidy_frame",
           "check_road_excites"]

#: The columns of a comparison's tidy table before its metrics.
SCENARIO_COLUMNS = ("controller", "road", "road_class", "speed", "seed")


class _Table(PerformanceTable):
    """A :class:`PerformanceTable` whose changes are ``nan`` against a zero baseline.

    A time off the ground is often zero for the baseline: the change of a
    zero against a zero is 0 %, of anything else against a zero ``nan``
    (``None`` in :meth:`to_dict`, so the JSON stays standard).
    """

    def improvement(self, column):
        if self.baseline is None or column not in self.values:
            return super().improvement(column)      # raises the usual errors
        base, values = self.values[self.baseline], self.values[column]
        return {m: (0.0 if values[m] == 0 else math.nan) if base[m] == 0
                else improvement_percent(values[m], base[m]) for m in self.metrics}

    def to_dict(self):
        out = super().to_dict()
        if out["improvement_percent"] is not None:
            out["improvement_percent"] = {
                c: {m: None if math.isnan(v) else v for m, v in changes.items()}
                for c, changes in out["improvement_percent"].items()}
        return out


def road_scenario(road, label=None):
    """The scenario columns of a road: ``road``, ``road_class``, ``speed``, ``seed``.

    Parameters
    ----------
    road : Road
        The road; its ``road_class``, ``speed`` and ``seed`` attributes
        are read where it has them (ISO 8608 roads, bumps, potholes).
    label : str, optional
        The road's name in the table; by default ``"ISO C"`` for an ISO
        8608 road of class C (as in a study) and the road function's name
        otherwise (``"step"``, ``"bump"``).

    Returns
    -------
    dict
    """
    road_class = getattr(road, "road_class", None)
    if label is None:
        label = f"ISO {road_class}" if road_class else repr(road).split("(")[0]
    speed = getattr(road, "speed", None)
    seed = getattr(road, "seed", None)
    return {"road": str(label), "road_class": road_class,
            "speed": math.nan if speed is None else float(speed),
            "seed": None if seed is None else int(seed)}


def tidy_frame(columns, metrics):
    """A tidy :class:`pandas.DataFrame` of a comparison (see the module's docstring).

    Parameters
    ----------
    columns : dict of sequence
        The :data:`SCENARIO_COLUMNS` and one column per metric, of equal length.
    metrics : sequence of str
        The metric columns, registry names (their units are looked up).

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    frame = pd.DataFrame({"controller": list(columns["controller"]),
                          "road": list(columns["road"]),
                          "road_class": pd.Series(list(columns["road_class"]), dtype=object),
                          "speed": np.asarray(columns["speed"], dtype=float),
                          "seed": pd.array(list(columns["seed"]), dtype="Int64")})
    for name in metrics:
        frame[name] = np.asarray(columns[name], dtype=float)
    frame.attrs = {"metrics": list(metrics), "units": {m: _unit(m) for m in metrics}}
    return frame


def _unit(name):
    try:
        return get_metric(name).unit
    except ValueError:                       # a metric of a table built by hand
        return ""


def described_road(road, speed=None, seed=None):
    """A road given as a Road or as a study's description, built and checked.

    Parameters
    ----------
    road : Road, callable, str or dict
        A road, or a description: a short name (``"iso8608:C"``, ``"C"``,
        ``"step"``; see :func:`mrcontrol.studies.builders.road_description`)
        or a dict ``{"kind": ..., **options}``.
    speed : float, optional
        Speed (m/s) of a described road driven at one; default 20.
    seed : int, optional
        Seed of a described random road; default 0.

    Returns
    -------
    road : Road
    label : str or None
        The description's label (``"ISO C"``); ``None`` for a Road.

    Raises
    ------
    ValueError
        For an unknown name, kind, class or option, or a ``speed`` or
        ``seed`` that the road does not take (a Road takes neither).
    """
    if not isinstance(road, (str, dict)):
        for name, value in (("speed", speed), ("seed", seed)):
            if value is not None:
                raise ValueError(f"{name}: only a road description (a name such as "
                                 f"'iso8608:C' or a dict {{'kind': ...}}) is built at a "
                                 f"{name}; road is already {road!r}")
        return check_road(road), None
    spec = normalise_roads(road_description(road, "road"))[0]
    kind = ROAD_KINDS[spec.kind]
    for name, value, applies in (("speed", speed, kind.speed), ("seed", seed, kind.random)):
        if value is not None and not applies:
            raise ValueError(f"{name}: a {spec.kind!r} road does not take a {name} "
                             f"(give {name}=None)")
    speed = positive(20.0 if speed is None else speed, "speed") if kind.speed else None
    seed = integer(0 if seed is None else seed, "seed", low=0) if kind.random else None
    check_road_options(spec, speed or 20.0, "road")
    return build_road(spec, speed, seed), spec.label


def check_road_excites(road, duration, dt):
    """Raise if ``road`` is flat over ``[0, duration]``: every metric would be zero.

    Parameters
    ----------
    road : Road
    duration, dt : float
        Simulated time and output period (s), both > 0.

    Raises
    ------
    ValueError
        Naming ``duration`` and the time the road starts, if it is known;
        or if ``duration`` or ``dt`` is not > 0.
    """
    duration, dt = positive(duration, "duration"), positive(dt, "dt")
    count = int(min(duration / dt, 100_000)) + 1
    times = np.union1d(np.linspace(0.0, duration, count),
                       [b for b in road.breakpoints if 0.0 <= b <= duration])
    if np.any(np.asarray(road(times)) != 0.0):
        return
    later = [b for b in road.breakpoints if b > duration]
    start = f" (it starts at t = {min(later):g} s)" if later else ""
    raise ValueError(f"duration {duration:g} s ends before the road excites the car: the road "
                     f"is flat (height 0) over [0, {duration:g}] s{start}, so every metric "
                     "would be zero; give a longer duration")

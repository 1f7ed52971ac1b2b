"""The source paper's Table 3: its printed values, its metrics and the reproduction."""

from __future__ import annotations

import control

from ..engine.simulation import simulate
from ..metrics.basic import PerformanceTable, improvement_percent
from ..metrics.registry import evaluate_metrics
from ..model.plant import quarter_car
from .scenario import PAPER_DT, PAPER_DURATION, paper_closed_loop, paper_step

__all__ = ["PAPER_TABLE3", "PAPER_METRICS", "paper_metrics", "paper_table", "paper_table_json"]

#: The rows of the paper's Table 3, by metric registry name
#: (:data:`mrcontrol.metrics.METRICS`): the RMS of the seat acceleration, the
#: sprung-mass acceleration, the seat displacement and the seat travel.
PAPER_METRICS = ("rms:a_p", "rms:a_s", "rms:x_p", "rms:seat_travel")

#: Table 3 of the paper as printed (RMS in SI units, improvements in %), by
#: the metric names of :data:`PAPER_METRICS`.
PAPER_TABLE3 = {
    "passive": {"rms:a_p": 4.0205, "rms:a_s": 3.6375, "rms:x_p": 0.0998,
                "rms:seat_travel": 0.0047},
    "semi_active": {"rms:a_p": 2.8609, "rms:a_s": 2.6248, "rms:x_p": 0.0949,
                    "rms:seat_travel": 0.0031},
    "improvement_percent": {"rms:a_p": -28.84, "rms:a_s": -27.84, "rms:x_p": -4.91,
                            "rms:seat_travel": -34.04},
}

# The paper's row labels of Table 3, by metric name.
_ROW_LABELS = dict(zip(PAPER_METRICS, ("seat acceleration x_p'' (m/s^2)",
                                       "sprung acceleration x_s'' (m/s^2)",
                                       "seat displacement x_p (m)",
                                       "seat travel x_p - x_s (m)")))


def paper_metrics(response):
    """The four RMS values of Table 3 from a response.

    Parameters
    ----------
    response : control.TimeResponseData
        A response with outputs ``a_p``, ``a_s``, ``x_p`` and
        ``seat_travel`` (any plant or closed loop of mrcontrol).

    Returns
    -------
    dict
        The metric names of :data:`PAPER_METRICS`, RMS values in SI units.

    Raises
    ------
    TypeError
        If ``response`` is not a :class:`control.TimeResponseData`.
    ValueError
        If it lacks one of the signals.
    """
    if not isinstance(response, control.TimeResponseData):
        raise TypeError("response must be a control.TimeResponseData, got "
                        f"{type(response).__name__}")
    return evaluate_metrics(response, list(PAPER_METRICS))


def paper_table(semi_active="paper", car=None, responses=None):
    """Simulate the paper's step and tabulate its Table 3.

    Parameters
    ----------
    semi_active : control.NonlinearIOSystem or "paper" or None, optional
        A closed loop with road input ``x_r`` for the "suspension controlled"
        column; ``"paper"`` (default) is :func:`paper_closed_loop`, ``None``
        gives only the passive column.
    car : QuarterCarParams, optional
        Plant parameters of the passive car (and of the ``"paper"`` closed
        loop); the paper's by default.
    responses : dict, optional
        Responses to :func:`paper_step` already simulated, by column name
        (``"passive"``, ``"semi_active"``); those given are not simulated
        again.

    Returns
    -------
    PerformanceTable
        Columns ``"passive"`` (the baseline) and, if given,
        ``"semi_active"``.
    """
    if responses is not None and not isinstance(responses, dict):
        raise TypeError(f"responses must be a dict by column name or None, got {responses!r}")
    responses = dict(responses or {})
    if not (semi_active is None or isinstance(semi_active, (str, control.InputOutputSystem))):
        raise TypeError("semi_active must be a python-control system with road input 'x_r', "
                        f"'paper' or None, got {semi_active!r}")
    unknown = set(responses) - {"passive", "semi_active"}
    if unknown:
        raise ValueError(f"responses: unknown column(s) {sorted(unknown)}; "
                         "use 'passive' and 'semi_active'")
    if isinstance(semi_active, str):
        if semi_active != "paper":
            raise ValueError(f"semi_active must be a system, 'paper' or None, got {semi_active!r}")
        semi_active = None if "semi_active" in responses else paper_closed_loop(car=car)
    systems = {"passive": quarter_car(car), "semi_active": semi_active}
    if semi_active is None and "semi_active" not in responses:
        del systems["semi_active"]
    road = paper_step()
    for name, system in systems.items():
        if name not in responses and system is not None:
            responses[name] = simulate(system, road, PAPER_DURATION, dt=PAPER_DT)
    columns = {name: paper_metrics(responses[name])
               for name in ("passive", "semi_active") if name in responses}
    return PerformanceTable(
        columns, baseline="passive", labels=_ROW_LABELS,
        title="Table 3: RMS on the paper's step (0.1 m at t = 0.5 s, 4 s)")


def paper_table_json(table):
    """The stable JSON layout of ``mrcontrol paper --json``.

    Parameters
    ----------
    table : PerformanceTable
        Result of :func:`paper_table`.

    Returns
    -------
    dict
        ``{"passive": {...}, "semi_active": {...} or None,
        "improvement_percent": {...} or None}`` keyed by the metric names of
        :data:`PAPER_METRICS`.

    Raises
    ------
    TypeError
        If ``table`` is not a :class:`PerformanceTable` with a ``"passive"``
        column.
    """
    if not isinstance(table, PerformanceTable) or "passive" not in table.values:
        raise TypeError("table must be a PerformanceTable from mrcontrol.paper.paper_table "
                        f"(with a 'passive' column), got {table!r}")
    passive = table.values["passive"]
    semi = table.values.get("semi_active")
    improvement = None
    if semi is not None:
        improvement = {k: improvement_percent(semi[k], passive[k]) for k in passive}
    return {"passive": passive, "semi_active": semi, "improvement_percent": improvement}

"""Side-by-side comparison of controllers: one road, or ISO 8608 classes and speeds.

Metrics are asked for by the names of the metric registry (``"rms:a_p"``,
``"a_w"``, ``"tyre_load_ratio"``; see :func:`mrcontrol.evaluate_metric`).
Both give tidy tables of one layout (:mod:`mrcontrol.studies.comparison_table`):
:meth:`Comparison.to_pandas` and the frame of :func:`compare_on_roads`.
Tyre lift-off is never silent: every comparison measures the time each
controller's tyre spends off the ground and warns, naming the controllers,
when it is not zero.
"""

from __future__ import annotations

import itertools
import warnings

import control
import numpy as np

from ..blocks.checks import integer, mapping, positive, real
from ..controllers import CONTROLLERS
from ..engine.batch import simulate_batch
from ..engine.simulation import simulate
from ..loop.closedloop import closed_loops
from ..metrics.basic import PerformanceTable
from ..metrics.registry import evaluate_metric, get_metric
from ..metrics.roadholding import static_tyre_load, tyre_load_ratio, tyre_off_ground_time
from ..model.params import QuarterCarParams
from ..roads.iso8608 import iso8608_road
from ..roads.profiles import check_road
from .comparison_plots import plot_comparison, plot_improvements
from .comparison_table import (
    _Table,
    check_road_excites,
    described_road,
    road_scenario,
    tidy_frame,
)

__all__ = ["Comparison", "compare", "compare_on_roads"]

#: Registered metrics that depend on the car's static load.
_LOAD_METRICS = {"tyre_load_ratio": tyre_load_ratio,
                 "tyre_off_ground_time": tyre_off_ground_time}


class Comparison:
    """Result of :func:`compare`: the metrics table and every response.

    Attributes
    ----------
    table : PerformanceTable
        Metrics by controller, with changes against the baseline (``nan``
        where the baseline is zero and the value is not).
    responses : dict of control.TimeResponseData
        Time responses by controller name.
    road : Road
        The road every controller was simulated on.
    off_ground : dict of float
        Time (s) each controller's tyre spent off the ground
        (:func:`mrcontrol.metrics.tyre_off_ground_time`); empty if the systems have
        no ``tyre_force`` output.
    scenario : dict
        The road's columns of :meth:`to_pandas`: ``road`` (its name),
        ``road_class``, ``speed`` (m/s) and ``seed``; by default read from
        ``road`` (:func:`mrcontrol.studies.comparison_table.road_scenario`).

    Raises
    ------
    TypeError
        If ``table`` is not a :class:`PerformanceTable`, ``responses`` not a
        dict of :class:`control.TimeResponseData` by name, ``road`` not a
        road (a callable of time) or ``off_ground`` not a dict by name.
    ValueError
        If a time off the ground is negative or not finite, or ``scenario``
        does not have exactly the keys ``road``, ``road_class``, ``speed``
        and ``seed``.

    Notes
    -----
    Its figures are :meth:`plot` (:func:`plot_comparison`) and
    :meth:`plot_improvements`.
    """

    def __init__(self, table, responses, road, off_ground=None, scenario=None):
        if not isinstance(table, PerformanceTable):
            raise TypeError(f"table must be a PerformanceTable, got {type(table).__name__}")
        responses = mapping(responses, "responses")
        if not all(isinstance(k, str) and isinstance(r, control.TimeResponseData)
                   for k, r in responses.items()):
            raise TypeError("responses must be a dict {name: control.TimeResponseData}, got "
                            f"{ {k: type(r).__name__ for k, r in responses.items()} }")
        off_ground = mapping({} if off_ground is None else off_ground, "off_ground")
        if not all(isinstance(k, str) for k in off_ground):
            raise TypeError(f"off_ground must be keyed by controller name, got {off_ground!r}")
        self.table = table
        self.responses = responses
        self.road = check_road(road)
        self.off_ground = {k: real(t, f"off_ground[{k!r}]", low=0.0)
                           for k, t in off_ground.items()}
        default = road_scenario(self.road)
        scenario = mapping(default if scenario is None else scenario, "scenario")
        if set(scenario) != set(default):
            raise ValueError(f"scenario must have the keys {', '.join(default)}, got "
                             f"{', '.join(map(str, scenario)) or 'none'}")
        self.scenario = scenario

    def plot(self, signals=("x_r", "a_p", "x_p"), **kwargs):
        """Overlay the time histories: :func:`plot_comparison`."""
        return plot_comparison(self, signals, **kwargs)

    def plot_improvements(self, metrics=None, ax=None):
        """Bar chart of each controller's change from the baseline: :func:`plot_improvements`."""
        return plot_improvements(self, metrics, ax)

    def improvement(self, name):
        """Changes (%) of controller ``name`` against the baseline, by metric."""
        return self.table.improvement(name)

    def to_dict(self):
        """The table as a plain ``dict`` (see :meth:`PerformanceTable.to_dict`)."""
        return self.table.to_dict()

    def to_json(self, **kwargs):
        """The table as JSON text (``kwargs`` go to :func:`json.dumps`)."""
        return self.table.to_json(**kwargs)

    def to_pandas(self):
        """The metrics as a tidy :class:`pandas.DataFrame`, one row per controller.

        The layout of :func:`compare_on_roads`: columns ``controller``,
        ``road``, ``road_class``, ``speed``, ``seed`` (:attr:`scenario`),
        then one column per metric, named as in the registry; the units
        are in ``frame.attrs["units"]`` (``{metric: unit}``). Tables of
        several roads or seeds are joined with :func:`pandas.concat`.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            If pandas is not installed (``pip install mrcontrol[study]``).
        """
        names = self.table.columns
        columns = {"controller": names,
                   **{k: [v] * len(names) for k, v in self.scenario.items()},
                   **{m: [self.table.values[c][m] for c in names] for m in self.table.metrics}}
        return tidy_frame(columns, self.table.metrics)

    def to_csv(self, path, **kwargs):
        """Write :meth:`to_pandas` as CSV (without the index; ``kwargs`` to ``to_csv``)."""
        self.to_pandas().to_csv(path, **{"index": False, **kwargs})

    def to_parquet(self, path, **kwargs):
        """Write :meth:`to_pandas` as Parquet (needs ``pyarrow``; ``kwargs`` to ``to_parquet``)."""
        self.to_pandas().to_parquet(path, **{"index": False, **kwargs})

    def __str__(self):
        return str(self.table)

    def __repr__(self):
        return f"Comparison(controllers={list(self.responses)}, road={self.road!r})"

    def _repr_html_(self):
        return self.table._repr_html_()


def _static_load(car, params):
    """The static tyre load of ``car`` with the declared plant masses of ``params``."""
    load = static_tyre_load(QuarterCarParams.coerce(car), params=params)
    if np.ndim(load):
        masses = {k: v for k, v in params.items() if np.ndim(v) and k.startswith("plant_m")}
        raise ValueError(f"params: a comparison takes one mass for every scenario, got "
                         f"{masses!r}")
    return load


def _metric_specs(metrics):
    """``[(name, label)]`` of registry names, checked (private)."""
    names = [metrics] if isinstance(metrics, str) else metrics
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise TypeError("metrics must be a registry metric name or a sequence of them, e.g. "
                        f"['rms:a_p', 'a_w'], got {metrics!r}")
    if not names:
        raise ValueError("metrics must name at least one metric")
    specs = []
    for name in dict.fromkeys(names):
        try:
            metric = get_metric(name)          # unknown names raise, listing the known ones
        except ValueError as error:
            raise ValueError(f"metrics: {str(error).removeprefix('name: ')}") from None
        specs.append((name, f"{metric.label} ({metric.unit})" if metric.unit else metric.label))
    return specs


def _check_signals(specs, systems):
    """Raise, naming the system and the signal, if a metric reads a signal a system lacks."""
    for name, _ in specs:
        for label, system in systems.items():
            available = [*system.output_labels, *system.state_labels, *system.input_labels]
            missing = [s for s in get_metric(name).signals if s not in available]
            if missing:
                raise ValueError(f"metrics: {name!r} reads {missing[0]!r}, which the system "
                                 f"of {label!r} lacks; its outputs are "
                                 f"{', '.join(system.output_labels)}")


def _evaluate(response, specs, load):
    """``{name: value}`` of every metric of ``specs`` on a (batch) response."""
    values = {}
    for name, _ in specs:
        if name in _LOAD_METRICS:          # the load of the car the loops were built with
            values[name] = _LOAD_METRICS[name](response, static_load=load)
        else:
            values[name] = evaluate_metric(response, name)
    return values


def _warn_lift_off(lifts, loop_options, stacklevel=3):
    """Warn, naming every controller whose tyre left the ground (``{name: text}``)."""
    if not lifts:
        return
    hint = "" if loop_options.get("tyre") == "unilateral" else (
        "; the linear tyre keeps pulling the wheel there, so its force is not physical: "
        "closed_loop(..., tyre='unilateral') models the lift-off")
    warnings.warn(
        "the tyre left the ground for " + "; ".join(f"{n} ({t})" for n, t in lifts.items())
        + hint, UserWarning, stacklevel=stacklevel)


def compare(controllers, road, duration, *, baseline="passive",
            metrics=("rms:a_p", "rms:a_s", "rms:x_p", "rms:seat_travel",
                     "rms:suspension_travel", "rms:tyre_force", "peak:a_p",
                     "peak:suspension_travel", "tyre_off_ground_time"), damper=None,
            car=None, params=None, engine=None, dt=1e-3, solve_ivp_kwargs=None,
            speed=None, seed=None, **loop_options):
    """Simulate several controllers on the same road and tabulate their metrics.

    Parameters
    ----------
    controllers : sequence of str, or dict
        Controller names of :data:`mrcontrol.CONTROLLERS`, or
        ``{name: controller}`` where a controller is a block (wired with
        :func:`mrcontrol.closed_loop`), ``None`` (the passive car), a name, or
        an already wired system with input ``x_r``.
    road : Road, callable, str or dict
        The road, e.g. :func:`mrcontrol.paper_step`, or its description
        as in a study (:func:`mrcontrol.studies.builders.road_description`):
        ``"iso8608:C"`` (or ``"C"``), ``"step"``, ``"paper_bump"``, or a
        dict ``{"kind": "iso8608", "class": "C", "length": 100.0}``.
    duration : float
        Simulated time (s); the road must leave zero before it ends.
    baseline : str or None, optional
        Name of the controller the others are compared with (default
        ``"passive"``); it is added if missing and a known name.
    metrics : str or sequence of str, optional
        Names of the metric registry (see :func:`mrcontrol.evaluate_metric`
        and :data:`mrcontrol.metrics.METRICS`); the table's rows, in this
        order. By default the RMS of the seat and body accelerations, seat
        displacement, seat travel, suspension travel and dynamic tyre
        force, the peaks of seat acceleration and suspension travel, and
        the time off the ground. The tyre metrics use the static load of
        ``car`` with the masses of ``params``.
    damper : optional
        Damper block or model for every closed loop (see
        :func:`mrcontrol.closed_loop`).
    car : QuarterCarParams, optional
        Plant parameters of the closed loops built here.
    params : dict, optional
        python-control parameter values for every simulation, keyed
        ``<block>_<name>`` (e.g. ``{"plant_m_s": 400.0}``); a key unknown
        to a system is an error.
    engine : {None, "python-control", "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate`; the fastest available by
        default.
    dt : float, optional
        Output sample period (s).
    solve_ivp_kwargs : dict, optional
        Solver options for the python-control engine.
    speed : float, optional
        Speed (m/s) of a described road driven at a speed (default 20).
    seed : int, optional
        Seed of a described random road (default 0).
    **loop_options
        Passed to :func:`mrcontrol.closed_loop`.

    Returns
    -------
    Comparison
        Its ``off_ground`` holds every controller's time off the ground.

    Raises
    ------
    ValueError
        If a controller, metric or road name is unknown (the message lists
        them), the baseline is not among the controllers, the road or
        duration is invalid, the road is zero over ``[0, duration]`` (the
        message says when it starts), or ``speed`` or ``seed`` is given
        for a road that does not take it.

    Warns
    -----
    UserWarning
        If a tyre left the ground, naming the controllers and their times
        off the ground (measured whatever ``metrics`` asks for).

    Examples
    --------
    >>> import mrcontrol
    >>> result = mrcontrol.compare(["passive", "skyhook_on_off"],
    ...                            mrcontrol.paper_step(), 1.0)
    >>> sorted(result.responses)
    ['passive', 'skyhook_on_off']
    """
    road, label = described_road(road, speed, seed)
    check_road_excites(road, duration, dt)
    specs = _metric_specs(metrics)
    if isinstance(controllers, str):
        controllers = [controllers]
    if not isinstance(controllers, dict):
        try:
            controllers = list(controllers)
        except TypeError:
            raise TypeError("controllers must be a name, a sequence of names or a dict "
                            f"{{name: controller}}, got {controllers!r}") from None
    if not controllers:
        raise ValueError("controllers must name at least one controller to compare; "
                         f"available controllers are {', '.join(CONTROLLERS)}")
    if baseline is not None and baseline not in controllers and baseline in CONTROLLERS:
        controllers = ({baseline: baseline, **controllers} if isinstance(controllers, dict)
                       else [baseline, *controllers])
    systems = closed_loops(controllers, damper=damper, car=car, **loop_options)
    if baseline is not None and baseline not in systems:
        raise ValueError(
            f"baseline {baseline!r} is not among the controllers {', '.join(systems)}")
    _check_signals(specs, systems)
    load = _static_load(car, params)
    options = {"solve_ivp_kwargs": solve_ivp_kwargs} if engine == "python-control" else {}
    responses = {name: simulate(system, road, duration, dt=dt, engine=engine, params=params,
                                **options)
                 for name, system in systems.items()}
    values = {name: _evaluate(resp, specs, load) for name, resp in responses.items()}
    off_ground = {name: float(tyre_off_ground_time(resp, static_load=load))
                  for name, resp in responses.items() if "tyre_force" in resp.output_labels}
    _warn_lift_off({n: f"{t * 1e3:.1f} ms" for n, t in off_ground.items() if t > 0},
                   loop_options)
    table = _Table(values, baseline=baseline, labels=dict(specs),
                   title=f"Comparison on {road!r}, {duration:g} s")
    return Comparison(table, responses, road, off_ground, road_scenario(road, label))


def compare_on_roads(controllers, road_classes=("A", "B", "C", "D", "E"), speeds=(10, 20, 30),
                     duration=5.0, *, seeds=(0,),
                     metrics=("a_w", "vdv", "tyre_load_ratio", "tyre_off_ground_time"),
                     damper=None, car=None,
                     params=None, engine=None, outputs=None, dt=1e-3, as_frame=None,
                     **loop_options):
    """Every controller on ISO 8608 roads of several classes and speeds, tabulated.

    The scenarios are every (class, speed, seed): the road
    ``iso8608_road(road_class, speed, speed * duration, seed=seed)``, as
    long as the distance driven. Each controller runs all of them in one
    :func:`mrcontrol.simulate_batch` call. One seed gives every class the
    same profile up to its scale (a factor 2 per class), so the classes
    differ in amplitude only, which isolates a controller's nonlinearity.

    Parameters
    ----------
    controllers : sequence of str, or dict
        As for :func:`compare` (names, blocks, ``None`` or wired systems).
    road_classes : str or sequence of str, optional
        ISO 8608 classes (``"ABCDE"`` or ``("A", "B")``), default A-E.
    speeds : sequence of float, optional
        Speeds (m/s), > 0; default 10, 20 and 30.
    duration : float, optional
        Simulated time (s), default 5; the comfort weighting needs >= 2.5 s.
    seeds : int or sequence of int, optional
        Seeds of the roads' phases, default ``(0,)``.
    metrics : str or sequence of str, optional
        Registry names (:func:`mrcontrol.evaluate_metric`); by default
        comfort (ISO 2631-1 ``a_w`` and VDV of the seat) and road holding
        (``tyre_load_ratio``, ``tyre_off_ground_time``).
    damper, car : optional
        Damper and plant parameters of the loops built here.
    params : dict, optional
        python-control parameters, the same for every scenario.
    engine : {None, "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate_batch`.
    outputs : sequence of str, optional
        Signals to record, all by default; name only those the metrics need
        to save memory (``tyre_force`` is added for the lift-off check).
    dt : float, optional
        Output sample period (s), default 1 ms.
    as_frame : bool or None, optional
        ``True``: a :class:`pandas.DataFrame`; ``False``: a ``dict``;
        ``None`` (default): a DataFrame if pandas is importable, else a dict.
    **loop_options
        Passed to :func:`mrcontrol.closed_loop`.

    Returns
    -------
    pandas.DataFrame or dict of numpy.ndarray
        One row per controller and scenario, the layout of
        :meth:`Comparison.to_pandas`: columns ``controller``, ``road``
        (``"ISO C"``), ``road_class``, ``speed``, ``seed`` and one per
        metric, with the units in ``frame.attrs["units"]``. Average the
        seeds with ``frame.groupby(["controller", "road_class",
        "speed"]).mean(numeric_only=True)``.

    Raises
    ------
    ValueError
        If a controller, class or metric is unknown, a speed or the
        duration is not > 0, or a list is empty.
    ImportError
        If ``as_frame=True`` and pandas is not installed.

    Warns
    -----
    UserWarning
        If a tyre left the ground, naming the controllers and the worst
        class and speed of each.
    """
    road_classes = list(road_classes)        # "ABCDE" or ("A", "B"): one letter each
    speeds = [positive(v, "speed") for v in np.atleast_1d(speeds).tolist()]
    seeds = [integer(s, "seed") for s in ([seeds] if np.ndim(seeds) == 0 else list(seeds))]
    duration = positive(duration, "duration")
    if not (road_classes and speeds and seeds):
        raise ValueError("road_classes, speeds and seeds must not be empty")
    specs = _metric_specs(metrics)
    if as_frame is not False:
        try:
            import pandas  # noqa: F401  (tidy_frame needs it)
        except ImportError:
            if as_frame:
                raise
            as_frame = False
    scenarios = list(itertools.product(road_classes, speeds, seeds))
    roads = [iso8608_road(c, v, v * duration, seed=s) for c, v, s in scenarios]
    systems = closed_loops(controllers, damper=damper, car=car, **loop_options)
    _check_signals(specs, systems)
    load = _static_load(car, params)
    columns = {"controller": [], "road": [], "road_class": [], "speed": [], "seed": [],
               **{name: [] for name, _ in specs}}
    lifts = {}
    for name, system in systems.items():
        record = outputs
        if outputs is not None and "tyre_force" in system.output_labels:
            record = list(dict.fromkeys([*outputs, "tyre_force"]))    # lift-off is checked
        batch = simulate_batch(system, roads, duration, params=params, engine=engine,
                               outputs=record, dt=dt)
        for key, value in _evaluate(batch, specs, load).items():
            columns[key].append(np.broadcast_to(value, len(roads)))
        if "tyre_force" in batch.output_labels:
            off = np.atleast_1d(tyre_off_ground_time(batch, static_load=load))
            if off.max() > 0:
                c, v, _ = scenarios[int(np.argmax(off))]
                lifts[name] = f"{off.max() * 1e3:.0f} ms on class {c} at {v:g} m/s"
        columns["controller"].append([name] * len(roads))
        columns["road"].append([f"ISO {c}" for c, _, _ in scenarios])
        for k, column in enumerate(("road_class", "speed", "seed")):
            columns[column].append([scenario[k] for scenario in scenarios])
    _warn_lift_off(lifts, loop_options)
    table = {key: np.concatenate(parts) for key, parts in columns.items()}
    return tidy_frame(table, [n for n, _ in specs]) if as_frame is not False else table

"""A study described as plain data: :class:`StudySpec`, read from and written to TOML.

A study is the cartesian product of its factors -- controllers (registry
names with their arguments), roads (plain descriptions such as
``{"kind": "iso8608", "class": "C", "length": 200.0}``), speeds, parameter
values and seeds -- simulated for ``duration`` seconds and reduced to
metrics of :mod:`mrcontrol.metrics.registry`. The spec holds only strings, numbers
and tuples, so it pickles and hashes; the blocks and roads are rebuilt from
it where the scenarios run (see :mod:`mrcontrol.studies.builders`).

Parameters are python-control keys (``plant_m_s``, ``controller_c_sky``):
a number (fixed), a list (a factor of those values) or a distribution
(``{"distribution": "uniform", "relative": 0.2}`` is the nominal value
+/- 20 %), drawn once per seed.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import numbers
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..blocks.checks import choice, positive, real, sequence
from .builders import (
    DISTRIBUTIONS,
    ROAD_KINDS,
    check_damper,
    check_road_options,
    controller_loops,
)
from .parts import (
    ControllerSpec,
    RoadSpec,
    check_unique,
    normalise_controllers,
    normalise_damper,
    normalise_metrics,
    normalise_params,
    normalise_roads,
    normalise_seeds,
)
from .plan import study_plan
from .toml_files import read_profile, read_text, read_toml, write_toml

__all__ = ["StudySpec", "MAX_SCENARIOS"]

#: Metrics of a study when none are given (valid for any duration).
DEFAULT_STUDY_METRICS = ("rms:a_p", "rms:a_s", "rms:suspension_travel", "tyre_load_ratio")

#: Most scenarios of a study (and values of one factor), checked before any is enumerated:
#: ten million scenarios are days of simulation and a table of gigabytes.
MAX_SCENARIOS = 10**7


def _too_many(count, what):
    return ValueError(f"{what} would give {count} scenarios, more than the limit of "
                      f"{MAX_SCENARIOS} (mrcontrol.studies.spec.MAX_SCENARIOS); split the "
                      "study or give fewer values")

#: What each factor accepts: the types of a single item, and words for the message.
_FACTORS = {
    "controllers": ((str, dict, ControllerSpec),
                    "a registry name, a list of names or dicts {'name': ...}, or a dict "
                    "{label: {'name': ...}}"),
    "roads": ((str, dict, RoadSpec), "a road description {'kind': ...} or a list of them"),
    "speeds": ((numbers.Real,), "a speed in m/s or a sequence of them"),
    "seeds": ((numbers.Integral,), "a count or a sequence of integer seeds"),
    "metrics": ((str,), "a metric name or a sequence of them"),
}


def _factor(value, name):
    """A factor's value as given if it is a single item, else as a list (checked)."""
    singles, accepted = _FACTORS[name]
    if isinstance(value, singles) and not isinstance(value, (bool, np.bool_)):
        return value
    try:
        count = len(value) if hasattr(value, "__len__") else None
        if count is not None and count > MAX_SCENARIOS:      # before anything is listed
            raise _too_many(count, f"{name} ({count} values)")
        if count is None and isinstance(value, Iterator):   # at most the limit + 1 items
            value = itertools.islice(value, MAX_SCENARIOS + 1)
        items = sequence(value, name)
    except TypeError:
        raise TypeError(f"{name} must be {accepted}, got {type(value).__name__}") from None
    if len(items) > MAX_SCENARIOS:
        raise _too_many(f"more than {MAX_SCENARIOS}", f"{name} (an iterator of more values)")
    return items


def _read_road_file(road, base):
    """Replace a measured road's ``file`` (relative to ``base``) by its profile."""
    kind = road.get("kind")
    if kind != "measured":
        raise ValueError(f"road {road.get('label', kind)!r}: 'file' is an option of a "
                         f"'measured' road only, not of a {kind!r} road")
    both = [k for k in ("distance", "height") if k in road]
    if both:
        raise ValueError(f"measured road {road.get('label', kind)!r} gives both 'file' and "
                         f"{' and '.join(map(repr, both))}; give the profile one way only")
    name = road.pop("file")
    if not isinstance(name, str):
        raise TypeError(f"measured road 'file' must be a path (a string), got {name!r}")
    road["distance"], road["height"] = read_profile(base / name)


@dataclass(frozen=True)
class StudySpec:
    """A study as plain data: factors, simulation settings and metrics.

    Every argument may be given in its loose form (names, lists, dicts) and
    is normalised to the frozen form on construction, then validated.

    Parameters
    ----------
    controllers : str, list or dict
        Registry names (``["passive", "skyhook"]``), dicts
        ``{"name": "skyhook", "label": "sky_soft", "c_sky": 1000.0}``, or a
        dict ``{label: {"name": ..., **kwargs}}`` (the TOML form).
    roads : str, dict or list of dicts
        Road descriptions ``{"kind": ..., **options}``; kinds and their
        options in :data:`mrcontrol.studies.builders.ROAD_KINDS`.
    speeds : sequence of float, optional
        Speeds (m/s) for the roads that have one; default ``(20.0,)``.
    params : dict, optional
        ``{key: number | list | {"distribution": ..., ...}}``; kept sorted
        by key (the order of their columns).
    seeds : int or sequence of int, optional
        Seeds of random roads and parameter draws (``>= 0``); an int ``n``
        means ``range(n)``. Default ``(0,)``.
    duration : float, optional
        Simulated time (s), default 4.
    dt : float, optional
        Output sample period (s), default 1 ms.
    step : float, optional
        Integration step (s); default ``None``, the system's own (1 ms, or
        less for a controller that declares a finer step).
    metrics : str or sequence of str, optional
        Registry names (:func:`mrcontrol.evaluate_metric`); default
        :data:`DEFAULT_STUDY_METRICS`.
    damper : str or dict, optional
        ``"paper"``, ``{"kind": "choi", ...}``, ``{"kind": "bouc_wen"}``;
        ``None`` is :func:`mrcontrol.closed_loop`'s default.
    engine : {None, "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate_batch`.

    Raises
    ------
    ValueError
        For an unknown controller, road kind or class, metric or parameter
        name, a factor with no values, or a value out of range; the
        message names the factor and the accepted values.
    TypeError
        For a value of the wrong type.

    Examples
    --------
    >>> from mrcontrol import StudySpec
    >>> spec = StudySpec(["passive", "skyhook"], [{"kind": "paper_step"}], duration=1.0)
    >>> StudySpec.from_toml(spec.to_toml()) == spec
    True
    """

    controllers: tuple
    roads: tuple
    speeds: tuple = (20.0,)
    params: tuple = ()
    seeds: tuple = (0,)
    duration: float = 4.0
    dt: float = 1e-3
    step: float | None = None
    metrics: tuple = DEFAULT_STUDY_METRICS
    damper: RoadSpec | None = None
    engine: str | None = None

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        speeds = _factor(self.speeds, "speeds")
        speeds = (speeds,) if isinstance(speeds, numbers.Real) else speeds
        put("controllers", normalise_controllers(_factor(self.controllers, "controllers")))
        put("roads", normalise_roads(_factor(self.roads, "roads")))
        put("speeds", tuple(positive(v, f"speeds[{k}]") for k, v in enumerate(speeds)))
        if self.params is not None and not isinstance(self.params, (dict, list, tuple)):
            raise TypeError("params must be a dict {key: number | list | distribution}, got "
                            f"{type(self.params).__name__}")
        put("params", normalise_params(self.params))
        seeds = _factor(self.seeds, "seeds")
        if isinstance(seeds, numbers.Integral) and seeds > MAX_SCENARIOS:
            raise _too_many(int(seeds), f"seeds={int(seeds)}")
        put("seeds", normalise_seeds(seeds))
        put("metrics", normalise_metrics(_factor(self.metrics, "metrics")))
        put("damper", normalise_damper(self.damper))
        put("duration", positive(self.duration, "duration"))
        put("dt", real(self.dt, "dt", low=0.0, low_open=True, high=self.duration))
        if self.step is not None:
            put("step", real(self.step, "step", low=0.0, low_open=True,
                             high=self.dt * (1 + 1e-9)))
        if self.engine is not None:
            choice(self.engine, "engine", ("numpy", "jax"))
        self._validate()

    def _validate(self):
        for factor, values, accepted in [
                ("controllers", self.controllers, "registry names of mrcontrol.CONTROLLERS"),
                ("roads", self.roads, f"descriptions of kinds {', '.join(ROAD_KINDS)}"),
                ("speeds", self.speeds, "speeds in m/s, > 0"),
                ("seeds", self.seeds, "integers >= 0, or a count"),
                ("metrics", self.metrics, "names of mrcontrol.METRICS")]:
            if not values:
                raise ValueError(f"{factor} has no values; give at least one ({accepted})")
        check_unique([c.label for c in self.controllers], "controller")
        check_unique([r.label for r in self.roads], "road")
        check_unique([p.name for p in self.params], "parameter")
        check_damper(self.damper)
        for k, road in enumerate(self.roads):
            check_road_options(road, self.speeds[0], f"roads[{k}]")
        loops = controller_loops(self)
        keys = set().union(*(loop_keys for _, loop_keys, _ in loops))
        for p in self.params:
            if p.name not in keys:
                raise ValueError(f"params: unknown parameter {p.name!r}; the parameters of "
                                 f"these controllers' loops are {', '.join(sorted(keys))}")
            if p.values is not None and not p.values:
                raise ValueError(f"params[{p.name!r}] has no values; give a number, a list "
                                 "of numbers or a distribution")
            if p.distribution is not None:
                DISTRIBUTIONS[p.distribution].check(p.options.to_dict(), f"params[{p.name!r}]")
        count = sum(group.size for group in study_plan(self))
        if count > MAX_SCENARIOS:
            raise _too_many(count, "this study's factors")
        from ..metrics.registry import get_metric

        for name in self.metrics:
            try:
                metric = get_metric(name)
            except ValueError as error:
                raise ValueError(f"metrics: {str(error).removeprefix('name: ')}") from None
            for label, _, outputs in loops:
                missing = [s for s in metric.signals if s not in outputs]
                if missing:
                    raise ValueError(
                        f"metric {name!r}: the loop of controller {label!r} has no output "
                        f"{missing[0]!r}; its outputs are {', '.join(outputs)}")

    # -- plain data ------------------------------------------------------------------
    def to_dict(self):
        """The spec as plain Python data (the structure of its TOML file).

        Returns
        -------
        dict
            Keys ``duration``, ``dt``, ``step``, ``speeds``, ``seeds``,
            ``metrics``, ``controllers`` (by label), ``roads`` (a list),
            ``params``, and ``damper``/``engine`` when set.
        """
        out = {"duration": self.duration, "dt": self.dt,
               "speeds": list(self.speeds), "seeds": list(self.seeds),
               "metrics": list(self.metrics)}
        if self.step is not None:
            out["step"] = self.step
        if self.engine is not None:
            out["engine"] = self.engine
        if self.damper is not None:
            out["damper"] = {"kind": self.damper.kind, **self.damper.options.to_dict()}
        out["params"] = {}
        for p in self.params:
            out["params"][p.name] = list(p.values) if p.values is not None else \
                {"distribution": p.distribution, **p.options.to_dict()}
        out["controllers"] = {c.label: {"name": c.name, **c.kwargs.to_dict()}
                              for c in self.controllers}
        out["roads"] = [{"kind": r.kind, "label": r.label, **r.options.to_dict()}
                        for r in self.roads]
        return out

    @classmethod
    def from_dict(cls, data):
        """Build a spec from :meth:`to_dict`'s structure (or a parsed TOML file).

        Parameters
        ----------
        data : dict
            At least ``controllers`` and ``roads``; other keys as the
            constructor's arguments.

        Returns
        -------
        StudySpec

        Raises
        ------
        ValueError
            For an unknown key (the message lists the accepted ones) or an
            invalid value (as the constructor).
        TypeError
            If ``data`` is not a dict, or a value has the wrong type.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"data must be a dict of a study's keys, got {type(data).__name__}")
        data = dict(data)
        accepted = [f for f in cls.__dataclass_fields__]
        unknown = sorted(set(data) - set(accepted), key=repr)
        if unknown:
            raise ValueError(f"unknown study key(s) {', '.join(map(repr, unknown))}; the "
                             f"accepted keys are {', '.join(accepted)}")
        for key in ("controllers", "roads"):
            if key not in data:
                raise ValueError(f"a study needs {key!r}")
        return cls(**data)

    def to_toml(self):
        """The spec as TOML text (read back by :meth:`from_toml`).

        Returns
        -------
        str
        """
        return write_toml(self.to_dict())

    @classmethod
    def from_toml(cls, source):
        """Read a spec from a TOML file or TOML text.

        A measured road may give ``file = "profile.csv"`` (two columns,
        distance and height, comma-separated) instead of arrays; the path is
        relative to the TOML file, and the profile is read into the spec.

        Parameters
        ----------
        source : str or os.PathLike
            A path to a ``.toml`` file, or the TOML text itself.

        Returns
        -------
        StudySpec

        Raises
        ------
        ValueError
            For malformed TOML (with the line), a file that is not UTF-8
            text, a measured road that gives both ``file`` and arrays, a
            malformed profile, or an invalid study; the message names the
            file.
        TypeError
            If ``source`` is not a str or path, or a value has the wrong type.
        OSError
            If a path cannot be read.
        """
        if not isinstance(source, (str, os.PathLike)):
            raise TypeError("source must be a path to a .toml file (str or os.PathLike) or "
                            f"TOML text (str), got {type(source).__name__}")
        text, base, where = source, Path.cwd(), "the study text"
        is_path = isinstance(source, os.PathLike) or (
            "\n" not in source and "=" not in source and source.strip() != "")
        if is_path:
            path = Path(source)
            text, base, where = read_text(path, "study file"), path.parent, f"{str(path)!r}"
        data = read_toml(text, where)
        try:
            roads = data.get("roads")
            for road in [roads] if isinstance(roads, dict) else roads or []:
                if isinstance(road, dict) and "file" in road:
                    _read_road_file(road, base)
            return cls.from_dict(data)
        except (TypeError, ValueError) as error:
            if not is_path:
                raise
            kind = TypeError if isinstance(error, TypeError) else ValueError
            raise kind(f"study file {where}: {error}") from None

    def digest(self):
        """A SHA-256 hex digest of the spec (same study, same digest).

        Returns
        -------
        str
        """
        text = json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def __repr__(self):
        return (f"StudySpec(controllers={[c.label for c in self.controllers]}, "
                f"roads={[r.label for r in self.roads]}, speeds={list(self.speeds)}, "
                f"params={[p.name for p in self.params]}, seeds=<{len(self.seeds)}>, "
                f"duration={self.duration!r}, metrics={list(self.metrics)})")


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
import json
import numbers
import os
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
from .toml_files import read_toml, write_toml

__all__ = ["StudySpec"]

#: Metrics of a study when none are given (valid for any duration).
DEFAULT_STUDY_METRICS = ("rms:a_p", "rms:a_s", "rms:suspension_travel", "tyre_load_ratio")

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
        return sequence(value, name)
    except TypeError:
        raise TypeError(f"{name} must be {accepted}, got {type(value).__name__}") from None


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
        put("seeds", normalise_seeds(_factor(self.seeds, "seeds")))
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
        """
        data = dict(data)
        accepted = [f for f in cls.__dataclass_fields__]
        unknown = sorted(set(data) - set(accepted))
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
            For malformed TOML (with the line) or an invalid study.
        OSError
            If a path cannot be read.
        """
        text, base = source, Path.cwd()
        is_path = isinstance(source, os.PathLike) or (
            isinstance(source, str) and "\n" not in source and "=" not in source)
        if is_path:
            path = Path(source)
            text, base = path.read_text(encoding="utf-8"), path.parent
        data = read_toml(text)
        for road in data.get("roads", []) or []:
            if isinstance(road, dict) and "file" in road:
                profile = np.loadtxt(base / road.pop("file"), delimiter=",", ndmin=2)
                road["distance"], road["height"] = profile[:, 0], profile[:, 1]
        return cls.from_dict(data)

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


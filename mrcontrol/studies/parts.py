"""The parts of a :class:`~mrcontrol.StudySpec`, and their loose forms normalised.

Controllers, roads, parameters, seeds, metrics and the damper may be given
loosely (names, lists, dicts, TOML tables); the functions here turn them
into frozen, hashable parts: :class:`ControllerSpec`, :class:`RoadSpec`,
:class:`ParamSpec`, with arguments as :class:`Options` (sorted key-value
pairs). Nothing here builds a block.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from ..blocks.checks import choice, integer, real
from .builders import DAMPER_KINDS, DISTRIBUTIONS, ROAD_KINDS, road_description

__all__ = ["Options", "ControllerSpec", "RoadSpec", "ParamSpec", "freeze", "thaw",
           "normalise_controllers", "normalise_roads", "normalise_params", "normalise_seeds",
           "normalise_metrics", "normalise_damper", "check_unique"]


class Options(tuple):
    """Keyword arguments frozen as sorted ``(key, value)`` pairs (private helper)."""

    __slots__ = ()

    def to_dict(self):
        """The pairs as a plain ``dict`` (nested values thawed too)."""
        return {k: thaw(v) for k, v in self}


def freeze(value, where):
    """A plain, hashable copy of a TOML-like value: dicts to :class:`Options`, lists to tuples."""
    if isinstance(value, dict):
        for key in value:
            if not isinstance(key, str):
                raise TypeError(f"{where}: keys must be strings, got {key!r}")
        return Options(sorted((k, freeze(v, f"{where}[{k!r}]")) for k, v in value.items()))
    if isinstance(value, (list, tuple, np.ndarray)):
        return tuple(freeze(v, f"{where}[{i}]") for i, v in enumerate(value))
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return real(value, where)
    if isinstance(value, str):
        return value
    raise TypeError(f"{where} must be a string, number, boolean, list or table (plain data "
                    f"that TOML can hold), got {type(value).__name__}")


def thaw(value):
    """The inverse of :func:`freeze`: ``Options`` to dicts, tuples to lists."""
    if isinstance(value, Options):
        return value.to_dict()
    if isinstance(value, tuple):
        return [thaw(v) for v in value]
    return value


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a study.

    Parameters
    ----------
    label : str
        Name of the controller in the results (unique in a study).
    name : str
        Registry name (:data:`mrcontrol.CONTROLLERS`), or ``"module:function"``
        of an importable factory that returns a controller block.
    kwargs : Options
        Arguments of the factory (plain data).
    """

    label: str
    name: str
    kwargs: Options = field(default_factory=Options)


@dataclass(frozen=True)
class RoadSpec:
    """One road of a study (see :data:`mrcontrol.studies.builders.ROAD_KINDS`).

    Parameters
    ----------
    label : str
        Name of the road in the results (unique in a study).
    kind : str
        Road kind, e.g. ``"iso8608"``, ``"paper_step"``, ``"measured"``.
    options : Options
        Its arguments (``class``, ``length``, ``distance``, ``height``...).
    """

    label: str
    kind: str
    options: Options = field(default_factory=Options)


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a study: fixed values (a factor) or a distribution.

    Parameters
    ----------
    name : str
        python-control key, e.g. ``"plant_m_s"``.
    values : tuple of float, optional
        The values of the factor (one value: fixed).
    distribution : {"uniform", "normal"}, optional
        Drawn once per seed instead, with ``options``.
    options : Options
        ``relative`` (and optional ``nominal``), or ``low``/``high``
        (uniform), or ``mean``/``std`` (normal).
    """

    name: str
    values: tuple | None = None
    distribution: str | None = None
    options: Options = field(default_factory=Options)


def _table(value, where):
    if isinstance(value, Options):
        return value.to_dict()
    if not isinstance(value, dict):
        raise TypeError(f"{where} must be a table (dict), got {type(value).__name__}")
    return dict(value)


def normalise_controllers(value):
    if isinstance(value, (str, ControllerSpec)):
        value = [value]
    if isinstance(value, dict):
        # a controller table's key is its label (neither may be silently dropped)
        for label, item in value.items():
            if isinstance(item, dict) and item.get("label", label) != label:
                raise ValueError(f"controllers[{label!r}] also gives label {item['label']!r}; "
                                 "a controller table's key is its label: give one of them")
        value = [{"label": k, **_table(v, f"controllers[{k!r}]")} for k, v in value.items()]
    out = []
    for k, item in enumerate(value):
        where = f"controllers[{k}]"
        if isinstance(item, ControllerSpec):
            out.append(item)
            continue
        item = {"name": item} if isinstance(item, str) else _table(item, where)
        name = item.pop("name", item.get("label"))
        label = item.pop("label", name)
        if not isinstance(name, str) or not isinstance(label, str):
            raise TypeError(f"{where} needs a registry name (a string), got {name!r}")
        out.append(ControllerSpec(label, name, freeze(item, where)))
    return tuple(out)


def _road_label(kind, options):
    if kind == "iso8608":
        return f"ISO {options.get('class', '?')}"
    return kind


def normalise_roads(value):
    if isinstance(value, (dict, RoadSpec, str)):
        value = [value]
    out = []
    for k, item in enumerate(value):
        where = f"roads[{k}]"
        if isinstance(item, RoadSpec):
            out.append(item)
            continue
        item = road_description(item, where) if isinstance(item, str) else _table(item, where)
        kind = choice(item.pop("kind", None), f"{where}['kind']", tuple(ROAD_KINDS))
        if "road_class" in item:
            if "class" in item:
                raise ValueError(f"{where} gives both 'class' and 'road_class' (the same "
                                 "option); give one of them")
            item["class"] = item.pop("road_class")
        if isinstance(item.get("class"), str):
            item["class"] = item["class"].upper()
        label = item.pop("label", None) or _road_label(kind, item)
        out.append(RoadSpec(str(label), kind, freeze(item, where)))
    return tuple(out)


def normalise_params(value):
    if isinstance(value, (list, tuple)) and all(isinstance(p, ParamSpec) for p in value):
        return tuple(value)
    out = []
    for name, item in _table(value or {}, "params").items():
        where = f"params[{name!r}]"
        if isinstance(item, ParamSpec):
            out.append(item)
            continue
        if isinstance(item, (dict, Options)):
            item = _table(item, where)
            if "values" in item:
                extra = set(item) - {"values"}
                if extra:
                    raise ValueError(f"{where}: 'values' takes no other keys, got {sorted(extra)}")
                item = item["values"]
            else:
                dist = choice(item.pop("distribution", None), f"{where}['distribution']",
                              tuple(DISTRIBUTIONS))
                out.append(ParamSpec(name, None, dist, freeze(item, where)))
                continue
        values = freeze(item if isinstance(item, (list, tuple, np.ndarray)) else [item], where)
        out.append(ParamSpec(name, tuple(real(v, f"{where} value") for v in values)))
    return tuple(sorted(out, key=lambda p: p.name))    # one order, whatever the dict's


def normalise_seeds(value):
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return tuple(range(integer(value, "seeds (a count)", low=1)))
    return tuple(integer(s, f"seeds[{k}]", low=0) for k, s in enumerate(value))


def normalise_metrics(value):
    value = (value,) if isinstance(value, str) else tuple(value)
    for k, name in enumerate(value):
        if not isinstance(name, str):
            raise TypeError(f"metrics[{k}] must be a metric name (str), got {name!r}")
    return value


def normalise_damper(value):
    if value is None or isinstance(value, RoadSpec):
        return value
    from ..damper.choi import ChoiPolynomialDamper

    if isinstance(value, ChoiPolynomialDamper):
        value = {"kind": "choi", "coefficients": value.coefficients.name,
                 "i_max": value.i_max, "v_fit": value.v_fit,
                 "extrapolation": value.extrapolation}
    item = {"kind": value} if isinstance(value, str) else _table(value, "damper")
    kind = choice(item.pop("kind", None), "damper['kind']", tuple(DAMPER_KINDS))
    return RoadSpec(kind, kind, freeze(item, "damper"))


def check_unique(labels, what):
    seen = set()
    for label in labels:
        if label in seen:
            raise ValueError(f"{what} label {label!r} appears twice; give each a distinct "
                             "'label'")
        seen.add(label)

"""Blocks and roads of a study, rebuilt from its plain description where it runs.

:data:`ROAD_KINDS` maps a road kind to its factory and options, and tells
whether the kind is driven at a speed (``speed``) and is random
(``random``: it takes the seed). :func:`road_description` reads the short
names of roads (``"step"``, ``"iso8608:C"``, ``"C"``). :data:`DAMPER_KINDS` and
:data:`DISTRIBUTIONS` do the same for the damper and parameter draws. A
worker calls :func:`build_loop` and :func:`build_road` on the plain data it
received; nothing built here is ever pickled.
"""

from __future__ import annotations

import functools
import importlib
import zlib
from dataclasses import dataclass

import numpy as np

from ..blocks.checks import block_name, choice, real

__all__ = ["ROAD_KINDS", "DAMPER_KINDS", "DISTRIBUTIONS", "RoadKind", "register_road_kind",
           "register_damper_kind", "road_description", "build_road",
           "build_loop", "build_controller", "controller_loops", "draw_parameter",
           "check_road_options", "check_damper"]


@dataclass(frozen=True)
class RoadKind:
    """A road kind of a study description.

    Parameters
    ----------
    factory : callable
        ``factory(speed, seed, **options) -> Road``.
    speed : bool
        Whether the road is driven at the study's speeds.
    random : bool
        Whether the road depends on the seed.
    required : tuple of str
        Options that must be given.
    optional : tuple of str
        Options that may be given.
    short : str or None
        The option that a short name ``"kind:VALUE"`` sets (``"class"`` for
        ``"iso8608:C"``); ``None``: the kind has no such short form.

    Raises
    ------
    TypeError
        If ``factory`` is not callable, ``speed`` or ``random`` is not a
        bool, ``required`` or ``optional`` is not a tuple of strings, or
        ``short`` is not one of its options.
    """

    factory: object
    speed: bool
    random: bool
    required: tuple = ()
    optional: tuple = ()
    short: str | None = None

    def __post_init__(self):
        if not callable(self.factory):
            raise TypeError(f"factory must be a callable factory(speed, seed, **options), "
                            f"got {self.factory!r}")
        for name in ("speed", "random"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        for name in ("required", "optional"):
            value = getattr(self, name)
            if not isinstance(value, tuple) or not all(isinstance(v, str) for v in value):
                raise TypeError(f"{name} must be a tuple of option names, got {value!r}")
        if self.short is not None and self.short not in (*self.required, *self.optional):
            raise TypeError(f"short must be None or one of the options "
                            f"{(*self.required, *self.optional)}, got {self.short!r}")


def _iso(speed, seed, **o):
    from ..roads.iso8608 import iso8608_road

    road_class = o.pop("class")
    return iso8608_road(road_class, speed, o.pop("length", 200.0), seed=seed, **o)


def _roads_module():
    from ..roads import profiles as roads

    return roads


def _measured(speed, seed, distance, height):
    from ..roads.iso8608 import measured_road

    return measured_road(distance, height, speed)


def _fixed(name):
    def make(speed, seed, **o):
        return getattr(_roads_module(), name)(**o)
    return make


def _driven(name):
    def make(speed, seed, **o):
        return getattr(_roads_module(), name)(speed=speed, **o)
    return make


#: Road kinds of a study: kind -> :class:`RoadKind`.
ROAD_KINDS = {
    "iso8608": RoadKind(_iso, True, True, ("class",),
                        ("length", "n_min", "n_max", "waviness", "zero_start"), "class"),
    "step": RoadKind(_fixed("step"), False, False, (), ("height", "t0")),
    "bump": RoadKind(_driven("bump"), True, False, (), ("height", "length", "t0")),
    "bump_train": RoadKind(_driven("bump_train"), True, False, (),
                           ("height", "length", "spacing", "count", "t0")),
    "pothole": RoadKind(_driven("pothole"), True, False, (), ("depth", "length", "t0", "edge")),
    "sine": RoadKind(_fixed("sine_road"), False, False, (),
                     ("amplitude", "frequency", "t0", "cycles")),
    "chirp": RoadKind(_fixed("chirp_road"), False, False, (),
                      ("amplitude", "f_start", "f_end", "duration", "t0", "method")),
    "measured": RoadKind(_measured, True, False, ("distance", "height")),
}


def _check_new_kind(name, kinds, what):
    """``name`` by the one name rule, and not a kind of ``kinds`` already."""
    block_name(name, "name")
    if name in kinds:
        raise ValueError(f"name: {what} kind {name!r} is already registered")


def register_road_kind(name, kind):
    """Make a road kind known to study descriptions by name.

    :mod:`mrcontrol.paper` registers ``"paper_step"`` and ``"paper_bump"``
    so; a user's own kind is registered the same way, before the study
    description that names it is checked.

    Parameters
    ----------
    name : str
        The kind, as a description names it (``{"kind": name, ...}``).
    kind : RoadKind
        Its factory and options.

    Raises
    ------
    ValueError
        If ``name`` is not an identifier or already a kind.
    TypeError
        If ``name`` is not a string or ``kind`` not a :class:`RoadKind`.
    """
    _check_new_kind(name, ROAD_KINDS, "road")
    if not isinstance(kind, RoadKind):
        raise TypeError(f"kind must be a RoadKind, got {type(kind).__name__}")
    ROAD_KINDS[name] = kind


def register_damper_kind(name, factory):
    """Make a damper model known to study descriptions by name.

    Parameters
    ----------
    name : str
        The kind, as a description names it (``"paper"`` or ``{"kind": name}``).
    factory : callable
        ``factory(**options) -> DamperModel``.

    Raises
    ------
    ValueError
        If ``name`` is not an identifier or already a kind.
    TypeError
        If ``name`` is not a string or ``factory`` not callable.
    """
    _check_new_kind(name, DAMPER_KINDS, "damper")
    if not callable(factory):
        raise TypeError(f"factory must be callable, got {type(factory).__name__}")
    DAMPER_KINDS[name] = factory


def _iso_classes():
    from ..roads.iso8608 import ISO8608_CLASSES

    return tuple(ISO8608_CLASSES)


def _known_roads():
    """Words for the road names :func:`road_description` accepts."""
    shorts = [f"{name}:<{kind.short}>" for name, kind in ROAD_KINDS.items() if kind.short]
    return (f"road kinds are {', '.join(ROAD_KINDS)}; short forms {', '.join(shorts)}; "
            f"a bare ISO 8608 class is one of {', '.join(_iso_classes())} "
            "(e.g. 'C', the same as 'iso8608:C')")


def road_description(value, where="road"):
    """A road description ``{"kind": ..., **options}`` from a short name or a dict.

    Short names: a kind of :data:`ROAD_KINDS` (``"step"``), ``"kind:VALUE"``
    for a kind with a short option (``"iso8608:C"``), or an ISO 8608 class
    alone (``"C"``). A dict is returned as a copy; its options are checked
    where it is built (:func:`check_road_options`).

    Parameters
    ----------
    value : str or dict
        The road's name or description.
    where : str, optional
        Name of the argument, for error messages.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        For an unknown name or class (the message lists kinds and classes).
    TypeError
        If ``value`` is neither a string nor a dict.

    Examples
    --------
    >>> road_description("iso8608:c") == road_description("C")
    True
    >>> road_description("C")
    {'kind': 'iso8608', 'class': 'C'}
    """
    if isinstance(value, dict):
        return dict(value)
    if not isinstance(value, str):
        raise TypeError(f"{where} must be a road name such as 'iso8608:C' or a description "
                        f"{{'kind': ...}}, got {type(value).__name__}")
    name, colon, option = (part.strip() for part in value.partition(":"))
    if not colon and name in ROAD_KINDS:
        return {"kind": name}
    if not colon and name.upper() in _iso_classes():
        return {"kind": "iso8608", "class": name.upper()}
    kind = ROAD_KINDS.get(name)
    if kind is None or not colon or kind.short is None or not option:
        raise ValueError(f"{where}: unknown road {value!r}; {_known_roads()}")
    if name == "iso8608":
        option = choice(option.upper(), f"{where} {value!r}: the ISO 8608 class",
                        _iso_classes())
    return {"kind": name, kind.short: option}


def _options(spec, where):
    kind = ROAD_KINDS[spec.kind]
    options = spec.options.to_dict()
    unknown = sorted(set(options) - set(kind.required) - set(kind.optional))
    missing = [k for k in kind.required if k not in options]
    accepted = ", ".join([*kind.required, *kind.optional]) or "none"
    if unknown:
        raise ValueError(f"{where}: unknown option(s) {', '.join(map(repr, unknown))} for a "
                         f"{spec.kind!r} road; its options are {accepted}")
    if missing:
        raise ValueError(f"{where}: a {spec.kind!r} road needs {', '.join(map(repr, missing))}")
    return options


def check_road_options(spec, speed, where="road"):
    """Check a road description by building it once.

    Parameters
    ----------
    spec : RoadSpec
    speed : float
        A speed to build it at (m/s).
    where : str, optional
        Name for error messages.

    Raises
    ------
    ValueError
        For an unknown kind, option or class, a missing option, or a value
        the road factory refuses (the message starts with ``where``).
    """
    options = _options(spec, where)
    if spec.kind == "iso8608":
        choice(options["class"], f"{where}['class']", _iso_classes())
    try:
        ROAD_KINDS[spec.kind].factory(speed, 0, **options)
    except (TypeError, ValueError) as error:
        raise type(error)(f"{where}: {error}") from None


def build_road(spec, speed, seed):
    """The road of a description at a speed and seed.

    Parameters
    ----------
    spec : RoadSpec
    speed : float
        Speed (m/s); ignored by kinds without one.
    seed : int or None
        Seed; ignored by kinds that are not random.

    Returns
    -------
    Road
    """
    kind = ROAD_KINDS[spec.kind]
    return kind.factory(speed if kind.speed else None, seed if kind.random else None,
                        **spec.options.to_dict())


def _choi(**options):
    from ..damper.choi import ChoiPolynomialDamper

    return ChoiPolynomialDamper(**options)


def _bouc_wen(**options):
    from ..damper.boucwen import SpencerBoucWen

    return SpencerBoucWen(**options)


DAMPER_KINDS = {"default": lambda: None, "choi": _choi,
                "bouc_wen": _bouc_wen}


def check_damper(spec):
    """Check a damper description by building it (``None`` is the default damper).

    Parameters
    ----------
    spec : RoadSpec or None

    Raises
    ------
    ValueError, TypeError
        If the damper factory refuses the options (message prefixed ``damper:``).
    """
    if spec is None:
        return
    try:
        DAMPER_KINDS[spec.kind](**spec.options.to_dict())
    except (TypeError, ValueError) as error:
        raise type(error)(f"damper: {error}") from None


def _factory(name):
    from ..controllers import CONTROLLERS

    if name in CONTROLLERS:
        return None
    module, colon, attribute = name.partition(":")
    if colon and module and attribute:
        try:
            factory = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError) as error:
            raise ValueError(f"controller factory {name!r} cannot be imported: {error}") \
                from None
        if callable(factory):
            return factory
    raise ValueError(f"unknown controller {name!r}; available controllers are "
                     f"{', '.join(CONTROLLERS)}, or 'module:function' of a factory")


def build_controller(spec):
    """The controller block of a :class:`~mrcontrol.studies.spec.ControllerSpec`.

    Parameters
    ----------
    spec : ControllerSpec

    Returns
    -------
    control.NonlinearIOSystem or None
        ``None`` for ``"passive"``.

    Raises
    ------
    ValueError, TypeError
        For an unknown name or arguments the factory refuses (the message
        names the controller).
    """
    from ..controllers import make_controller

    factory = _factory(spec.name)
    kwargs = spec.kwargs.to_dict()
    try:
        return make_controller(spec.name, **kwargs) if factory is None else factory(**kwargs)
    except (TypeError, ValueError) as error:
        raise type(error)(f"controller {spec.label!r}: {error}") from None


@functools.lru_cache(maxsize=32)
def build_loop(controller, damper):
    """The closed loop of a controller and damper description (cached per process).

    Parameters
    ----------
    controller : ControllerSpec
    damper : RoadSpec or None

    Returns
    -------
    control.InterconnectedSystem
    """
    from ..loop.closedloop import closed_loop

    model = None if damper is None else DAMPER_KINDS[damper.kind](**damper.options.to_dict())
    block = build_controller(controller)
    return closed_loop(block, damper=model) if block is not None else closed_loop(None)


def loop_parameters(loop):
    """Every python-control parameter of a loop with its default value."""
    from ..engine.graph import system_graph

    return system_graph(loop).params()


def controller_loops(spec):
    """``(label, parameter keys, output labels)`` of each controller's loop.

    Parameters
    ----------
    spec : StudySpec

    Returns
    -------
    list of tuple
    """
    out = []
    for c in spec.controllers:
        loop = build_loop(c, spec.damper)
        out.append((c.label, frozenset(loop_parameters(loop)), tuple(loop.output_labels)))
    return out


class _Distribution:
    """A parameter distribution: its option sets and a draw (private)."""

    def __init__(self, draw, forms):
        self.draw_one, self.forms = draw, forms

    def check(self, options, where):
        keys = set(options)
        for form in self.forms:
            if keys <= set(form) and keys >= {k for k in form if k != "nominal"}:
                for key, value in options.items():
                    low = 0.0 if key in ("relative", "std") else None
                    real(value, f"{where}[{key!r}]", low=low, low_open=key == "relative")
                if options.get("low", 0.0) >= options.get("high", 1.0):
                    raise ValueError(f"{where}: low must be < high, got {options}")
                return
        forms = " or ".join("{" + ", ".join(f) + "}" for f in self.forms)
        raise ValueError(f"{where}: the options of this distribution are {forms} "
                         "(nominal optional), got " + (", ".join(sorted(keys)) or "none"))


def _uniform(rng, nominal, relative=None, low=None, high=None):
    if relative is not None:
        low, high = nominal * (1.0 - relative), nominal * (1.0 + relative)
    return rng.uniform(low, high)


def _normal(rng, nominal, relative=None, mean=None, std=None):
    if relative is not None:
        mean, std = nominal, abs(nominal) * relative
    return mean + std * rng.standard_normal()


#: Parameter distributions: ``uniform`` (``relative`` half-width about the
#: nominal, or ``low``/``high``) and ``normal`` (``relative`` standard
#: deviation, or ``mean``/``std``).
DISTRIBUTIONS = {
    "uniform": _Distribution(_uniform, (("relative", "nominal"), ("low", "high"))),
    "normal": _Distribution(_normal, (("relative", "nominal"), ("mean", "std"))),
}


def draw_parameter(spec, seed, default):
    """The value of a distribution parameter for one seed (reproducible).

    The generator is seeded with ``(seed, crc32(name))``: the same seed
    gives the same car for every controller (common random numbers), and
    each parameter has its own stream, independent of the road's phases.

    Parameters
    ----------
    spec : ParamSpec
        A parameter with a distribution.
    seed : int
        Scenario seed, >= 0.
    default : float
        The loop's default value, the nominal unless ``nominal`` is given.

    Returns
    -------
    float
    """
    options = spec.options.to_dict()
    nominal = real(options.pop("nominal", default), f"params[{spec.name!r}]['nominal']")
    rng = np.random.default_rng([int(seed), zlib.crc32(spec.name.encode())])
    return float(DISTRIBUTIONS[spec.distribution].draw_one(rng, nominal, **options))

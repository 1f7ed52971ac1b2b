"""One registry of metrics, evaluated by name on single or multi-trace responses.

A metric is a function of a response (or of a response and a signal name),
registered once with a label and a unit; comparisons, batch results, tuning
and studies then ask for it by name::

    evaluate_metrics(resp, ["a_w", "vdv:a_s", "rms:suspension_travel", "tyre_load_ratio"])

Names of *per-signal* metrics take the signal after a colon (``"rms:a_p"``,
``"peak:F_MR"``); some have a default signal (``"a_w"`` is ``"a_w:a_p"``, the
seat). Adding a metric is one function and one :func:`register_metric`
call; the function gets a response and returns a float for a single
response and one value per trace for a multi-trace one (the measures of
:mod:`mrcontrol.metrics`, :mod:`mrcontrol.metrics.comfort` and
:mod:`mrcontrol.metrics.roadholding` all do).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from dataclasses import dataclass

import control

from ..model.signals import SIGNAL_DESCRIPTIONS
from .basic import peak, rms
from .comfort import crest_factor, mtvv, vdv, weighted_rms
from .roadholding import damper_power, tyre_load_ratio, tyre_off_ground_time

__all__ = ["Metric", "METRICS", "register_metric", "get_metric", "evaluate_metric",
           "evaluate_metrics"]

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Metric:
    """A registered metric (see :func:`register_metric`).

    Parameters
    ----------
    name : str
        Registered name, or ``"name:signal"`` once bound to a signal.
    function : callable
        ``function(response)``, or ``function(response, signal)`` for a
        per-signal metric.
    label : str
        Human-readable description; ``{signal}`` is replaced by the signal.
    unit : str
        SI unit; ``{unit}`` is replaced by the signal's unit.
    per_signal : bool
        Whether the metric takes a signal name.
    signal : str or None
        The signal it is bound to, or its default signal.
    """

    name: str
    function: Callable
    label: str
    unit: str
    per_signal: bool = False
    signal: str | None = None

    def __post_init__(self):
        for field in ("name", "label", "unit"):
            if not isinstance(getattr(self, field), str):
                raise TypeError(f"{field} must be a string, got {getattr(self, field)!r}")
        if not callable(self.function):
            raise TypeError(f"function must be callable, got {self.function!r}")
        if not isinstance(self.per_signal, bool):
            raise TypeError(f"per_signal must be True or False, got {self.per_signal!r}")
        if self.signal is not None and not isinstance(self.signal, str):
            raise TypeError(f"signal must be a signal name or None, got {self.signal!r}")

    def __call__(self, response):
        """Evaluate on a response: a float, or one value per trace."""
        if not self.per_signal:
            return self.function(response)
        if self.signal is None:
            raise ValueError(
                f"metric {self.name!r} needs a signal: use '{self.name}:<signal>', "
                f"e.g. '{self.name}:a_p'")
        return self.function(response, self.signal)


#: Registered metrics by name (per-signal ones under their bare name).
METRICS: dict[str, Metric] = {}


def register_metric(name, function, *, label=None, unit="", per_signal=False, signal=None,
                    replace=False):
    """Register a metric under a name.

    Parameters
    ----------
    name : str
        A Python-identifier-like name (letters, digits, ``_``), without a
        colon.
    function : callable
        ``function(response) -> float or array`` (one value per trace for a
        multi-trace response), or ``function(response, signal)`` with
        ``per_signal=True``. It should be a module-level function, so that
        it can be sent to worker processes.
    label : str, optional
        Description (default: the name); may contain ``{signal}``.
    unit : str, optional
        SI unit, ``""`` if dimensionless; may contain ``{unit}``, the unit
        of the signal (:data:`mrcontrol.model.SIGNAL_DESCRIPTIONS`).
    per_signal : bool, optional
        Whether the metric is used as ``"name:signal"``.
    signal : str, optional
        Default signal of a per-signal metric, used for the bare name.
    replace : bool, optional
        Replace a metric already registered under ``name`` (else an error).

    Returns
    -------
    Metric

    Raises
    ------
    ValueError
        If the name is malformed or taken (and ``replace`` is false).
    TypeError
        If ``function`` is not callable.

    Examples
    --------
    >>> from mrcontrol import evaluate_metric, peak, register_metric, rms
    >>> def seat_peak_to_rms(response):
    ...     return peak(response, "a_p") / rms(response, "a_p")
    >>> register_metric("seat_peak_to_rms", seat_peak_to_rms, label="seat peak/RMS")
    Metric(name='seat_peak_to_rms', ...)
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a string, got {name!r}")
    if not _NAME.match(name):
        raise ValueError(
            f"name must be letters, digits and '_' (no colon), got {name!r}")
    if not callable(function):
        raise TypeError(f"function must be callable, got {type(function).__name__}")
    for argument, value in (("per_signal", per_signal), ("replace", replace)):
        if not isinstance(value, bool):
            raise TypeError(f"{argument} must be True or False, got {value!r}")
    for argument, value in (("label", label), ("unit", unit), ("signal", signal)):
        if value is not None and not isinstance(value, str):
            raise TypeError(f"{argument} must be a string, got {value!r}")
    if name in METRICS and not replace:
        raise ValueError(f"a metric {name!r} is registered already; pass replace=True")
    if signal is not None and not per_signal:
        raise ValueError("signal is the default signal of a per-signal metric")
    metric = Metric(name, function, name if label is None else label,
                    "" if unit is None else unit, per_signal, signal)
    METRICS[name] = metric
    return metric


def _known():
    fixed = [n for n, m in METRICS.items() if not m.per_signal]
    families = [f"{n}:<signal>" for n, m in METRICS.items() if m.per_signal]
    return f"registered metrics are {', '.join(fixed)}; per signal {', '.join(families)}"


def get_metric(name):
    """The registered metric of a name, bound to its signal (``"rms:a_p"``).

    Parameters
    ----------
    name : str
        ``"name"`` or ``"name:signal"``.

    Returns
    -------
    Metric
        Callable on a response, with the label and unit of its signal.

    Raises
    ------
    ValueError
        If the name is unknown (the message lists the registered ones), a
        signal is given to a metric that takes none, or a per-signal metric
        without a default gets none.
    """
    if not isinstance(name, str):
        raise TypeError(f"name: a metric name must be a string, got {name!r}; {_known()}")
    base, colon, signal = name.partition(":")
    metric = METRICS.get(base)
    if metric is None:
        raise ValueError(f"name: unknown metric {name!r}; {_known()}")
    if colon and not metric.per_signal:
        raise ValueError(f"metric {base!r} takes no signal, got {name!r}")
    if not metric.per_signal:
        return metric
    signal = signal or metric.signal
    if not signal:
        return metric    # raises when called, with the fix in the message
    unit = SIGNAL_DESCRIPTIONS.get(signal, ("", ""))[1]
    return dataclasses.replace(metric, name=f"{base}:{signal}", signal=signal,
                   label=metric.label.replace("{signal}", signal),
                   unit=metric.unit.replace("{unit}", unit))


def evaluate_metric(response, name):
    """Evaluate one metric by name.

    Parameters
    ----------
    response : control.TimeResponseData
        A single or multi-trace response.
    name : str
        Metric name, e.g. ``"a_w"``, ``"rms:a_p"``, ``"tyre_load_ratio"``.

    Returns
    -------
    float or numpy.ndarray
        The value, or one value per trace for a multi-trace response.

    Raises
    ------
    ValueError
        If the name is unknown (the message lists the registered ones) or
        the response lacks a signal the metric needs.
    TypeError
        If ``response`` is not a :class:`control.TimeResponseData`.
    """
    metric = get_metric(name)
    return metric(_check_response(response))


def _check_response(response):
    if not isinstance(response, control.TimeResponseData):
        raise TypeError("response must be a control.TimeResponseData (e.g. from "
                        f"mrcontrol.simulate), got {type(response).__name__}")
    return response


def evaluate_metrics(response, names):
    """Evaluate several metrics by name.

    Parameters
    ----------
    response : control.TimeResponseData
        A single or multi-trace response.
    names : str or iterable of str
        Metric names.

    Returns
    -------
    dict
        ``{name: value}`` in the order of ``names``.

    Raises
    ------
    ValueError
        As :func:`evaluate_metric`, for the first name that fails.
    """
    if isinstance(names, str):
        names = [names]
    elif not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise TypeError(f"names must be a metric name or a list of them, got {names!r}")
    try:
        metrics = [get_metric(name) for name in names]    # all names checked first
    except ValueError as error:
        raise ValueError(f"names: {error}") from None
    response = _check_response(response)
    return {name: metric(response) for name, metric in zip(names, metrics)}


class _Bound:
    """``function(response, signal)`` with a fixed signal; picklable."""

    def __init__(self, function, signal):
        self.function, self.signal = function, signal

    def __call__(self, response):
        return self.function(response, self.signal)

    def __repr__(self):
        return f"{self.function.__name__}(response, {self.signal!r})"


for _args in [
    ("rms", rms, "RMS of {signal}", "{unit}", None),
    ("peak", peak, "peak |{signal}|", "{unit}", None),
    ("a_w", weighted_rms, "Wk-weighted RMS a_w of {signal}", "{unit}", "a_p"),
    ("vdv", vdv, "vibration dose value (Wk) of {signal}", "m/s^1.75", "a_p"),
    ("mtvv", mtvv, "MTVV (Wk, 1 s running RMS) of {signal}", "{unit}", "a_p"),
    ("crest_factor", crest_factor, "crest factor (Wk) of {signal}", "", "a_p"),
]:
    register_metric(_args[0], _args[1], label=_args[2], unit=_args[3], per_signal=True,
                    signal=_args[4])
for _args in [
    ("tyre_load_ratio", tyre_load_ratio, "dynamic tyre load RMS / static load", ""),
    ("tyre_off_ground_time", tyre_off_ground_time, "time with the tyre off the ground", "s"),
    ("travel_rms", _Bound(rms, "suspension_travel"), "suspension travel RMS", "m"),
    ("travel_peak", _Bound(peak, "suspension_travel"), "suspension travel peak", "m"),
    ("force_peak", _Bound(peak, "F_MR"), "MR damper force peak", "N"),
    ("power", damper_power, "mean power dissipated by the MR damper", "W"),
]:
    register_metric(_args[0], _args[1], label=_args[2], unit=_args[3])
del _args

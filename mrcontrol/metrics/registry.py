"""One registry of metrics, evaluated by name on single or multi-trace responses.

A metric is a function of a response (or of a response and a signal name),
registered once with a label and a unit; comparisons, batch results, tuning
and studies then ask for it by name::

    evaluate_metrics(resp, ["a_w", "vdv:a_s", "rms:suspension_travel", "tyre_load_ratio"])

Every quantity has one name. Names of *per-signal* metrics take the signal
after a colon (``"rms:a_p"``, ``"peak:F_MR"``); some have a default signal
(``"a_w"`` is ``"a_w:a_p"``, the seat). Adding a metric is one function and
one :func:`register_metric` call; the function gets a response and returns
a float for a single response and one value per trace for a multi-trace one
(the measures of :mod:`mrcontrol.metrics`, :mod:`mrcontrol.metrics.comfort`
and :mod:`mrcontrol.metrics.roadholding` all do).

A metric declares the signals it reads (``Metric.signals``), so that a
study or a batch records only those and checks them against a system's
outputs by name. A per-signal metric that is a plain reduction over time
(``"rms"``, ``"peak"``) also carries that reduction, written for any array
namespace (:func:`mrcontrol.metrics.rms_reduction`): the same function
evaluates it on a response and inside a JAX trace
(:func:`mrcontrol.analysis.metric_gradient`, :func:`mrcontrol.tune`'s
gradient method).
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Callable
from dataclasses import dataclass

import control

from ..blocks.checks import block_name
from ..model.signals import SIGNAL_DESCRIPTIONS
from .basic import peak, peak_reduction, rms, rms_reduction
from .comfort import crest_factor, mtvv, vdv, weighted_rms
from .roadholding import damper_power, tyre_load_ratio, tyre_off_ground_time

__all__ = ["Metric", "METRICS", "register_metric", "get_metric", "evaluate_metric",
           "evaluate_metrics", "traceable_metrics"]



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
    signals : tuple of str
        The signals the metric reads from a response (its bound signal for
        a per-signal metric).
    reduction : callable or None
        For a per-signal metric that reduces its signal over time:
        ``reduction(values, time=None)``, array-namespace generic (see
        :func:`mrcontrol.metrics.rms_reduction`); ``None`` otherwise. A
        metric with a reduction is *traceable*: :meth:`traced` evaluates it
        on JAX arrays.
    """

    name: str
    function: Callable
    label: str
    unit: str
    per_signal: bool = False
    signal: str | None = None
    signals: tuple = ()
    reduction: Callable | None = None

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
        if not isinstance(self.signals, tuple) or \
                not all(isinstance(n, str) for n in self.signals):
            raise TypeError(f"signals must be a tuple of signal names, got {self.signals!r}")
        if self.reduction is not None and not callable(self.reduction):
            raise TypeError(f"reduction must be callable or None, got {self.reduction!r}")

    def __call__(self, response):
        """Evaluate on a response: a float, or one value per trace."""
        if not self.per_signal:
            return self.function(response)
        if self.signal is None:
            raise ValueError(
                f"metric {self.name!r} needs a signal: use '{self.name}:<signal>', "
                f"e.g. '{self.name}:a_p'")
        return self.function(response, self.signal)

    @property
    def traceable(self):
        """Whether :meth:`traced` can evaluate the metric (it has a reduction and a signal)."""
        return self.reduction is not None and self.signal is not None

    def traced(self, outputs, time=None):
        """Evaluate on arrays of any namespace (JAX tracers included).

        Parameters
        ----------
        outputs : dict
            Samples by signal name, time along the last axis (e.g.
            :attr:`mrcontrol.analysis.TracedResponse.outputs`).
        time : array, optional
            Sample times of non-uniform sampling; ``None`` for uniform.

        Returns
        -------
        array
            The metric, of the namespace of the samples.

        Raises
        ------
        ValueError
            If the metric has no reduction or its signal is not in
            ``outputs``.
        """
        if not self.traceable:
            raise ValueError(f"metric {self.name!r} cannot be traced; traceable metrics are "
                             f"{', '.join(traceable_metrics())}")
        if self.signal not in outputs:
            raise ValueError(f"metric {self.name!r} reads {self.signal!r}, which is not among "
                             f"the outputs {', '.join(outputs)}")
        return self.reduction(outputs[self.signal], time)


#: Registered metrics by name (per-signal ones under their bare name).
METRICS: dict[str, Metric] = {}


def register_metric(name, function, *, label=None, unit="", per_signal=False, signal=None,
                    signals=(), reduction=None, replace=False):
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
    signals : sequence of str, optional
        Signals a metric that is not per-signal reads (a per-signal metric
        reads its own signal).
    reduction : callable, optional
        For a per-signal metric equal to a reduction over time of its
        signal: ``reduction(values, time=None)`` written for any array
        namespace, which makes the metric traceable by JAX
        (:func:`mrcontrol.analysis.metric_gradient`).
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
    block_name(name, "name")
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
    if isinstance(signals, str) or not isinstance(signals, (list, tuple)) or \
            not all(isinstance(n, str) for n in signals):
        raise TypeError(f"signals must be a sequence of signal names, got {signals!r}")
    if per_signal and signals:
        raise ValueError("signals is for a metric that is not per-signal; a per-signal "
                         "metric reads its own signal")
    if reduction is not None and not callable(reduction):
        raise TypeError(f"reduction must be callable or None, got {reduction!r}")
    if reduction is not None and not per_signal:
        raise ValueError("reduction is the reduction over time of a per-signal metric")
    metric = Metric(name, function, name if label is None else label,
                    "" if unit is None else unit, per_signal, signal,
                    (signal,) if per_signal and signal else tuple(signals), reduction)
    METRICS[name] = metric
    return metric


def _known(name=None):
    fixed = [n for n, m in METRICS.items() if not m.per_signal]
    families = [f"{n}:<signal>" for n, m in METRICS.items() if m.per_signal]
    text = f"registered metrics are {', '.join(fixed)}; per signal {', '.join(families)}"
    if isinstance(name, str):
        close = difflib.get_close_matches(name.partition(":")[0], list(METRICS), n=1)
        if close:
            text += f" (did you mean {close[0]!r}?)"
    return text


def traceable_metrics():
    """Names of the metric families that JAX can trace (those with a reduction).

    Returns
    -------
    list of str
        ``"name:<signal>"`` for each per-signal metric with a reduction.
    """
    return [f"{n}:<signal>" for n, m in METRICS.items() if m.reduction is not None]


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
        raise ValueError(f"name: unknown metric {name!r}; {_known(name)}")
    if colon and not metric.per_signal:
        raise ValueError(f"metric {base!r} takes no signal, got {name!r}")
    if not metric.per_signal:
        return metric
    signal = signal or metric.signal
    if not signal:
        return metric    # raises when called, with the fix in the message
    unit = SIGNAL_DESCRIPTIONS.get(signal, ("", ""))[1]
    return dataclasses.replace(metric, name=f"{base}:{signal}", signal=signal,
                               signals=(signal,),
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


for _args in [
    ("rms", rms, "RMS of {signal}", "{unit}", None, rms_reduction),
    ("peak", peak, "peak |{signal}|", "{unit}", None, peak_reduction),
    ("a_w", weighted_rms, "Wk-weighted RMS a_w of {signal}", "{unit}", "a_p", None),
    ("vdv", vdv, "vibration dose value (Wk) of {signal}", "m/s^1.75", "a_p", None),
    ("mtvv", mtvv, "MTVV (Wk, 1 s running RMS) of {signal}", "{unit}", "a_p", None),
    ("crest_factor", crest_factor, "crest factor (Wk) of {signal}", "", "a_p", None),
]:
    register_metric(_args[0], _args[1], label=_args[2], unit=_args[3], per_signal=True,
                    signal=_args[4], reduction=_args[5])
for _args in [
    ("tyre_load_ratio", tyre_load_ratio, "dynamic tyre load RMS / static load", "",
     ("tyre_force",)),
    ("tyre_off_ground_time", tyre_off_ground_time, "time with the tyre off the ground", "s",
     ("tyre_force",)),
    ("power", damper_power, "mean power dissipated by the MR damper", "W", ("F_MR", "v_rel")),
]:
    register_metric(_args[0], _args[1], label=_args[2], unit=_args[3], signals=_args[4])
del _args

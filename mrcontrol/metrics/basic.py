"""Performance metrics of time responses and tables that compare them.

The paper's comparison (its Table 3) is the RMS value of four signals over
the whole simulated window, and the relative change against the passive
car::

    improvement (%) = (controlled - baseline) / |baseline| * 100

which is negative when the controlled car is better (smaller RMS), as the
paper prints it. The paper's four metrics are
:data:`mrcontrol.paper.PAPER_METRICS`.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np

from ..blocks.checks import real, real_array

__all__ = [
    "COMPARISON_METRICS",
    "response_metrics",
    "rms",
    "peak",
    "signal",
    "improvement_percent",
    "PerformanceTable",
]

#: Metrics of :func:`mrcontrol.compare`: key -> (signal, statistic, row label).
COMPARISON_METRICS = {
    "seat_acceleration": ("a_p", "rms", "seat acceleration RMS (m/s^2)"),
    "sprung_acceleration": ("a_s", "rms", "sprung acceleration RMS (m/s^2)"),
    "seat_displacement": ("x_p", "rms", "seat displacement RMS (m)"),
    "seat_travel": ("seat_travel", "rms", "seat travel RMS (m)"),
    "suspension_travel": ("suspension_travel", "rms", "suspension travel RMS (m)"),
    "tyre_force": ("tyre_force", "rms", "dynamic tyre force RMS (N)"),
    "seat_acceleration_peak": ("a_p", "peak", "seat acceleration peak (m/s^2)"),
    "suspension_travel_peak": ("suspension_travel", "peak", "suspension travel peak (m)"),
}


def response_metrics(response, metrics=None):
    """Evaluate metrics of a response.

    Parameters
    ----------
    response : control.TimeResponseData
        A response of a mrcontrol plant or closed loop.
    metrics : dict, optional
        ``{key: (signal, statistic, label)}`` with statistic ``"rms"`` or
        ``"peak"``; :data:`COMPARISON_METRICS` by default.

    Returns
    -------
    dict
        Metric values by key.

    Raises
    ------
    ValueError
        If a statistic is unknown or a signal is missing from the response.
    """
    if not isinstance(response, control.TimeResponseData):
        raise TypeError("response must be a control.TimeResponseData, got "
                        f"{type(response).__name__}")
    metrics = COMPARISON_METRICS if metrics is None else metrics
    if not isinstance(metrics, dict):
        raise TypeError("metrics must be a dict {key: (signal, 'rms' | 'peak', label)}, got "
                        f"{type(metrics).__name__}")
    statistics = {"rms": rms, "peak": peak}
    values = {}
    for key, spec in metrics.items():
        if not isinstance(spec, (tuple, list)) or len(spec) < 2 or \
                not all(isinstance(v, str) for v in spec[:2]):
            raise TypeError(f"metrics[{key!r}] must be (signal, 'rms' | 'peak'[, label]), "
                            f"got {spec!r}")
        name, statistic = spec[:2]
        if statistic not in statistics:
            raise ValueError(
                f"metric {key!r}: unknown statistic {statistic!r}; use 'rms' or 'peak'")
        values[key] = statistics[statistic](response, name)
    return values


def signal(data, name=None):
    """Return the time vector and the samples of one signal.

    Parameters
    ----------
    data : control.TimeResponseData or array_like
        A response (then ``name`` picks an output, or a state or input if no
        output has that name), or the samples themselves. A multi-trace
        response (``data.ntraces > 0``, e.g. the result of a batch of
        simulations) gives one row of samples per trace.
    name : str, optional
        Signal name; required for a response with several outputs.

    Returns
    -------
    time : numpy.ndarray or None
        Sample times, or ``None`` for plain samples.
    values : numpy.ndarray
        The samples: shape ``(n_times,)`` for a single response or plain
        samples (flattened), ``(n_traces, n_times)`` for a multi-trace
        response.

    Raises
    ------
    ValueError
        If the name is unknown (the message lists the available signals) or
        the samples are empty or not finite.
    TypeError
        If ``data`` is neither a response nor real samples, or ``name`` is
        not a string.
    """
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name must be a signal name (str) or None, got {name!r}")
    if isinstance(data, control.TimeResponseData):
        # The raw arrays y, x, u are not squeezed or transposed: (signals, n_times)
        # for one trace, (signals, n_traces, n_times) for several (or
        # (n_traces, n_times) when there is a single signal).
        groups = [("y", data.output_labels), ("x", data.state_labels),
                  ("u", data.input_labels)]
        if name is None:
            if data.noutputs != 1:
                raise ValueError(
                    "name is required for a response with several outputs; "
                    f"outputs are {', '.join(data.output_labels)}")
            name = data.output_labels[0]
        for attribute, labels in groups:
            if labels and name in labels:
                raw = np.asarray(getattr(data, attribute), dtype=float)
                if data.ntraces > 0 and raw.ndim == 2:
                    raw = raw[np.newaxis]
                values = np.atleast_2d(raw)[labels.index(name)]
                time = np.asarray(data.time, dtype=float)
                break
        else:
            available = [label for _, labels in groups for label in (labels or [])]
            raise ValueError(
                f"name: unknown signal {name!r}; available signals are "
                f"{', '.join(available)}")
        multi = data.ntraces > 0
        if not np.all(np.isfinite(values)):
            raise ValueError(f"data: signal {name!r} has non-finite samples")
    else:
        try:
            time, values, multi = None, real_array(data, "data"), False
        except ValueError:
            raise ValueError("data has non-finite samples") from None
    values = np.asarray(values, dtype=float)
    values = values.reshape(values.shape[0], -1) if multi else values.ravel()
    if values.size == 0:
        raise ValueError(f"data: the signal {name or ''!r} has no samples")
    return time, values


def _per_trace(value):
    """A reduced value as ``float`` for one trace, as an array for several (private).

    ``value`` is the result of a reduction over the last (time) axis of the
    samples :func:`signal` returns: a 0-d array for a single response, 1-d
    for a multi-trace one.
    """
    value = np.asarray(value, dtype=float)
    return float(value) if value.ndim == 0 else value


def _window(time, values, t_range):
    if t_range is None:
        return time, values
    if time is None:
        raise ValueError("t_range needs a time response, not plain samples")
    if not isinstance(t_range, (tuple, list)) or len(t_range) != 2:
        raise TypeError(f"t_range must be a pair (start, end) of times (s), got {t_range!r}")
    start, end = (real(v, "t_range") for v in t_range)
    if not start < end:
        raise ValueError(f"t_range must be (start, end) with start < end, got {t_range!r}")
    keep = (time >= start) & (time <= end)
    if not keep.any():
        raise ValueError(f"t_range {t_range!r} holds no sample")
    return time[keep], values[..., keep]


def _time_mean(time, values):
    """Time average of samples over the last axis (private helper of the measures).

    The mean of the samples for uniform sampling (or plain samples, ``time``
    ``None``), as in the paper; the trapezoidal time average otherwise.
    """
    if time is None or values.shape[-1] < 3:
        return np.mean(values, axis=-1)
    steps = np.diff(time)
    if np.allclose(steps, steps[0], rtol=1e-9, atol=0):
        return np.mean(values, axis=-1)
    return np.trapezoid(values, time, axis=-1) / (time[-1] - time[0])


def rms(data, name=None, *, t_range=None):
    """Root-mean-square value of a signal.

    For uniformly sampled signals (what :func:`mrcontrol.simulate` returns)
    this is the RMS of the samples, as in the paper; for non-uniform
    sampling it is the trapezoidal time average.

    Parameters
    ----------
    data : control.TimeResponseData or array_like
        A response (single or multi-trace) or plain samples.
    name : str, optional
        Signal name in the response (e.g. ``"a_p"``).
    t_range : (float, float), optional
        Time window (s), inclusive; the whole response by default.

    Returns
    -------
    float or numpy.ndarray
        A float, or one value per trace for a multi-trace response.

    Raises
    ------
    ValueError
        As :func:`signal`, or for an empty or reversed ``t_range``.

    Examples
    --------
    >>> from mrcontrol import rms
    >>> round(rms([3.0, -4.0]), 6)
    3.535534
    """
    time, values = _window(*signal(data, name), t_range)
    # Scaled by the peak, so that squares of large samples cannot overflow.
    scale = np.max(np.abs(values), axis=-1, keepdims=True)
    unit = np.where(scale > 0, scale, 1.0)
    return _per_trace(scale[..., 0] * np.sqrt(_time_mean(time, (values / unit) ** 2)))


def peak(data, name=None, *, t_range=None):
    """Largest absolute value of a signal.

    Parameters
    ----------
    data : control.TimeResponseData or array_like
        A response (single or multi-trace) or plain samples.
    name : str, optional
        Signal name in the response.
    t_range : (float, float), optional
        Time window (s), inclusive.

    Returns
    -------
    float or numpy.ndarray
        A float, or one value per trace for a multi-trace response.

    Raises
    ------
    ValueError
        As :func:`rms`.
    """
    _, values = _window(*signal(data, name), t_range)
    return _per_trace(np.max(np.abs(values), axis=-1))


def improvement_percent(value, baseline):
    """Relative change against a baseline, in percent (the paper's formula).

    Parameters
    ----------
    value : float
        Metric of the controlled system.
    baseline : float
        Metric of the baseline (non-zero).

    Returns
    -------
    float
        ``100 (value - baseline) / |baseline|``: negative is a reduction.

    Raises
    ------
    ValueError
        If ``baseline`` is zero, a value is not finite, or the change
        overflows the float range.
    TypeError
        If a value is not a real number.

    Examples
    --------
    >>> from mrcontrol.metrics import improvement_percent
    >>> round(improvement_percent(2.8609, 4.0205), 2)
    -28.84
    """
    value, baseline = real(value, "value"), real(baseline, "baseline")
    if baseline == 0:
        raise ValueError("baseline must be non-zero to compute a relative change")
    with np.errstate(over="ignore"):
        change = 100.0 * (np.float64(value) - baseline) / abs(baseline)
    if not math.isfinite(change):
        raise ValueError(f"the change of value {value!r} against baseline {baseline!r} "
                         "overflows the float range")
    return float(change)


class PerformanceTable:
    """Metrics of several systems side by side, with changes against a baseline.

    Parameters
    ----------
    values : dict
        ``{column: {metric: value}}``; every column has the same metrics.
    baseline : str, optional
        Column the others are compared with; improvements are omitted if
        ``None``.
    labels : dict, optional
        Row labels by metric key (the key itself by default).
    title : str, optional
        Printed above the table.

    Examples
    --------
    >>> from mrcontrol.metrics import PerformanceTable
    >>> table = PerformanceTable({"passive": {"a": 2.0}, "fuzzy": {"a": 1.5}},
    ...                          baseline="passive")
    >>> table.improvement("fuzzy")
    {'a': -25.0}
    """

    def __init__(self, values, baseline=None, labels=None, title=None):
        if not isinstance(values, dict) or not values or \
                not all(isinstance(v, dict) for v in values.values()):
            raise TypeError("values must be a non-empty dict {column: {metric: value}}, got "
                            f"{values!r}")
        columns = list(values)
        metrics = list(values[columns[0]])
        for column in columns:
            if list(values[column]) != metrics:
                raise ValueError(
                    f"column {column!r} has metrics {list(values[column])}, "
                    f"expected {metrics}")
        if baseline is not None and (not isinstance(baseline, str) or baseline not in values):
            raise ValueError(f"baseline {baseline!r} is not a column; columns are "
                             f"{', '.join(map(str, columns))}")
        if labels is not None and (not isinstance(labels, dict) or
                                   not all(isinstance(v, str) for v in labels.values())):
            raise TypeError(f"labels must be a dict {{metric: label}} or None, got {labels!r}")
        if title is not None and not isinstance(title, str):
            raise TypeError(f"title must be a string or None, got {title!r}")
        self.values = {c: {m: real(values[c][m], f"values[{c!r}][{m!r}]") for m in metrics}
                       for c in columns}
        self.columns = columns
        self.metrics = metrics
        self.baseline = baseline
        self.labels = {m: (labels or {}).get(m, m) for m in metrics}
        self.title = title

    def improvement(self, column):
        """Changes of ``column`` against the baseline, in percent, by metric."""
        if self.baseline is None:
            raise ValueError("the table has no baseline")
        if column not in self.values:
            raise ValueError(
                f"unknown column {column!r}; columns are {', '.join(self.columns)}")
        base = self.values[self.baseline]
        return {m: improvement_percent(self.values[column][m], base[m]) for m in self.metrics}

    def to_dict(self):
        """Plain ``dict`` with ``values``, ``baseline`` and ``improvement_percent``."""
        improvements = None
        if self.baseline is not None:
            improvements = {c: self.improvement(c) for c in self.columns if c != self.baseline}
        return {"values": self.values, "baseline": self.baseline,
                "improvement_percent": improvements}

    def to_json(self, **kwargs):
        """The table as JSON text (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict(), **kwargs)

    def __str__(self):
        others = [c for c in self.columns if c != self.baseline] if self.baseline else []
        header = ["Parameter", *self.columns, *[f"{c} vs {self.baseline} (%)" for c in others]]
        rows = []
        for m in self.metrics:
            cells = [self.labels[m], *[f"{self.values[c][m]:.4f}" for c in self.columns]]
            cells += [f"{self.improvement(c)[m]:+.2f}" for c in others]
            rows.append(cells)
        widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

        def line(cells):
            first = cells[0].ljust(widths[0])
            return "  ".join([first, *(c.rjust(w) for c, w in zip(cells[1:], widths[1:]))])

        text = [line(header), "  ".join("-" * w for w in widths), *map(line, rows)]
        if self.title:
            text.insert(0, self.title)
        return "\n".join(text)

    def __repr__(self):
        return f"PerformanceTable(columns={self.columns}, baseline={self.baseline!r})"

    def _repr_html_(self):
        return "<pre>" + str(self).replace("&", "&amp;").replace("<", "&lt;") + "</pre>"

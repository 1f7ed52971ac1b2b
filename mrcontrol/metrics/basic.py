"""Performance metrics of time responses and tables that compare them.

The paper's comparison (its Table 3) is the RMS value of four signals over
the whole simulated window, and the relative change against the passive
car::

    improvement (%) = (controlled - baseline) / |baseline| * 100

which is negative when the controlled car is better (smaller RMS), as the
paper prints it. The paper's four metrics are
:data:`mrcontrol.paper.PAPER_METRICS`.

:func:`rms_reduction` and :func:`peak_reduction` are the reductions over
time themselves, written for any array namespace with numpy's API (numpy
or ``jax.numpy``): :func:`rms` and :func:`peak` apply them to a response's
samples, and :func:`mrcontrol.analysis.metric_gradient` to the traced
samples of a JAX simulation (through the metric registry).
"""

from __future__ import annotations

import json
import math

import control
import numpy as np

from ..blocks.checks import real, real_array

__all__ = [
    "rms",
    "peak",
    "rms_reduction",
    "peak_reduction",
    "signal",
    "improvement_percent",
    "PerformanceTable",
]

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


def _namespace(values):
    """The array namespace of ``values``: numpy for numpy data, else the array's own."""
    if isinstance(values, (np.ndarray, np.generic, float, int, list, tuple)):
        return np
    namespace = getattr(values, "__array_namespace__", None)
    return np if namespace is None else namespace()


def _uniform(time, count):
    """``None`` for uniform sampling (or plain samples), else the sample times."""
    if time is None or count < 3:
        return None
    steps = np.diff(time)
    return None if np.allclose(steps, steps[0], rtol=1e-9, atol=0) else time


def _mean(xp, time, values):
    """Time average over the last axis: the sample mean, or trapezoidal over ``time``."""
    if time is None:
        return xp.mean(values, axis=-1)
    return xp.trapezoid(values, time, axis=-1) / (time[-1] - time[0])


def _time_mean(time, values):
    """Time average of samples over the last axis (private helper of the measures).

    The mean of the samples for uniform sampling (or plain samples, ``time``
    ``None``), as in the paper; the trapezoidal time average otherwise.
    """
    return _mean(np, _uniform(time, values.shape[-1]), values)


def _samples(values, time):
    """``(xp, values, time)`` with numpy data checked; traced (JAX) arrays as given."""
    xp = _namespace(values)
    if xp is not np:
        return xp, values, time
    values = real_array(values, "values")
    if values.ndim == 0 or values.shape[-1] == 0:
        raise ValueError("values must hold samples along its last axis (time), got "
                         f"shape {values.shape}")
    if time is not None:
        time = real_array(time, "time")
        if time.shape != values.shape[-1:] or (time.size > 1 and np.any(np.diff(time) <= 0)):
            raise ValueError(f"time must be {values.shape[-1]} increasing sample times, one "
                             f"per sample of values, got shape {time.shape}")
        time = _uniform(time, time.size)
    return xp, values, time


def _scaled(values, xp=np):
    """``(scale, values / scale)``: the peak over the last axis (kept), samples within [-1, 1].

    Powers of the scaled samples neither overflow (samples of 1e160) nor
    underflow (1e-160); a measure multiplies its result back by ``scale``. A
    row of zeros keeps the scale 0 and its samples.
    """
    scale = xp.max(xp.abs(values), axis=-1, keepdims=True)
    return scale, values / xp.where(scale > 0, scale, 1.0)


def _rms(xp, values, time):
    # Scaled by the peak, so that squares of large samples cannot overflow.
    scale, unit = _scaled(values, xp)
    return scale[..., 0] * xp.sqrt(_mean(xp, time, unit**2))


def _peak(xp, values):
    return xp.max(xp.abs(values), axis=-1)


def rms_reduction(values, time=None):
    """RMS over the last axis of samples of any array namespace (numpy, ``jax.numpy``).

    Parameters
    ----------
    values : array
        Samples, time along the last axis.
    time : array, optional
        Sample times: for non-uniform sampling the RMS is the trapezoidal
        time average; for uniform sampling, or ``None`` (default), the RMS
        of the samples, as :func:`rms` computes it.

    Returns
    -------
    array
        One value per row of ``values`` (0-d for 1-d samples), of the
        namespace of ``values``; traceable and differentiable by JAX.

    Raises
    ------
    ValueError
        For numpy data: non-finite samples, no sample, or ``time`` not one
        increasing time per sample (traced arrays are not checked).
    TypeError
        If the samples are not real numbers.
    """
    return _rms(*_samples(values, time))


def peak_reduction(values, time=None):
    """Largest absolute value over the last axis, for any array namespace.

    Parameters
    ----------
    values : array
        Samples, time along the last axis.
    time : array, optional
        Unused (the peak does not depend on the sampling); accepted so that
        every reduction of the metric registry has one signature.

    Returns
    -------
    array
        One value per row of ``values``, of the namespace of ``values``.

    Raises
    ------
    ValueError, TypeError
        As :func:`rms_reduction`.
    """
    xp, values, _ = _samples(values, time)
    return _peak(xp, values)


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
    return _per_trace(_rms(np, values, _uniform(time, values.shape[-1])))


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
    return _per_trace(_peak(np, values))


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

"""Ride-comfort measures of ISO 2631-1: a_w, running RMS and MTVV, VDV, crest factor.

Every measure takes a response (single or multi-trace) and a signal name,
weights the signal with :func:`mrcontrol.metrics.apply_weighting` (``weighting=None``
for the unweighted value) and returns a float, or one value per trace for a
multi-trace response. The definitions (ISO 2631-1, clauses 6.1 and 6.3)::

    a_w      = [ 1/T  integral a_w(t)^2 dt ]^(1/2)            weighted RMS
    a_w(t0)  = [ 1/tau integral_{t0-tau}^{t0} a_w(t)^2 dt ]^(1/2)   running RMS, tau = 1 s
    MTVV     = max over t0 of a_w(t0)
    VDV      = [ integral a_w(t)^4 dt ]^(1/4)                 (m/s^1.75)
    crest factor = max |a_w(t)| / a_w

The RMS is the mean of the samples (uniform sampling), as in
:func:`mrcontrol.rms`; the VDV integral is the trapezoidal rule. Every
measure divides the samples by their peak before it raises them to a power
and multiplies the result back, so that samples of 1e160 do not overflow
(nor samples of 1e-160 underflow).
"""

from __future__ import annotations

import numpy as np

from ..blocks.checks import positive, real_array
from .basic import _per_trace, _rms, _scaled
from .weighting import apply_weighting

__all__ = ["weighted_rms", "running_rms", "mtvv", "vdv", "crest_factor",
           "COMFORT_REACTIONS", "comfort_reaction"]

#: ISO 2631-1 Annex C, likely reactions to an overall a_w (m/s^2) in public
#: transport: ``(low, high, label)``, each band ``low <= a_w < high``. The
#: bands overlap, as in the standard.
COMFORT_REACTIONS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, np.inf, "extremely uncomfortable"),
)

_COMMON = """data : control.TimeResponseData or array_like
        A response (single or multi-trace), or plain samples with ``dt``.
    name : str, optional
        Signal in the response, e.g. ``"a_p"`` (seat acceleration, m/s^2).
    weighting : {"Wk", "Wd", "Wf"} or None, optional
        ISO 2631-1 weighting (default ``"Wk"``, vertical); ``None`` for the
        unweighted signal.
    dt : float, optional
        Sample period (s) of plain samples.
    discard : float, optional
        Seconds of the weighted signal dropped from the start (start-up
        transient of the filter, see :func:`mrcontrol.metrics.apply_weighting`),
        default 0."""

_RAISES = """ValueError
        As :func:`mrcontrol.metrics.apply_weighting`: unknown weighting or signal,
        too short or too coarsely sampled signal."""


def _doc(function):
    function.__doc__ = function.__doc__.replace("{common}", _COMMON).replace(
        "{raises}", _RAISES)
    return function


@_doc
def weighted_rms(data, name=None, weighting="Wk", *, dt=None, discard=0.0):
    """Frequency-weighted RMS acceleration a_w (ISO 2631-1, 6.1).

    Parameters
    ----------
    {common}

    Returns
    -------
    float or numpy.ndarray
        a_w (m/s^2 for an acceleration), one value per trace for a
        multi-trace response.

    Raises
    ------
    {raises}
    """
    _, values = apply_weighting(data, name, weighting, dt=dt, discard=discard)
    return _per_trace(_rms(np, values, None))


@_doc
def running_rms(data, name=None, weighting="Wk", *, window=1.0, dt=None, discard=0.0):
    """Running RMS of the weighted signal with linear integration (ISO 2631-1, eq. 2).

    The value at ``t0`` is the RMS of the samples in the window
    ``(t0 - window, t0]``; it is given from the first full window on.

    Parameters
    ----------
    {common}
    window : float, optional
        Integration time ``tau`` (s), default 1 s (the standard's).

    Returns
    -------
    time : numpy.ndarray
        End time ``t0`` (s) of each window.
    values : numpy.ndarray
        Running RMS, shape ``(n_windows,)`` or ``(n_traces, n_windows)``.

    Raises
    ------
    {raises}
        Also if the kept signal is shorter than one window.
    """
    time, values = apply_weighting(data, name, weighting, dt=dt, discard=discard)
    window = positive(window, "window")
    if time.size < 2:
        raise ValueError("data: the running RMS needs at least two samples")
    step = (time[-1] - time[0]) / (time.size - 1)
    if window > time.size * step:
        raise ValueError(
            f"the signal ({time.size} samples, {time.size * step:.4g} s) is shorter than "
            f"the running-RMS window of {window:g} s")
    count = max(int(round(window / step)), 1)
    if count > time.size:
        raise ValueError(
            f"the signal ({time.size} samples, {time.size * step:.4g} s) is shorter than "
            f"the running-RMS window of {window:g} s")
    scale, unit = _scaled(values)
    squares = np.cumsum(unit**2, axis=-1)
    squares = np.concatenate([np.zeros(squares.shape[:-1] + (1,)), squares], axis=-1)
    mean = (squares[..., count:] - squares[..., :-count]) / count
    return time[count - 1:], scale * np.sqrt(np.maximum(mean, 0.0))


@_doc
def mtvv(data, name=None, weighting="Wk", *, window=1.0, dt=None, discard=0.0):
    """Maximum transient vibration value: largest 1 s running RMS (ISO 2631-1, eq. 3).

    Parameters
    ----------
    {common}
    window : float, optional
        Running-RMS integration time (s), default 1 s.

    Returns
    -------
    float or numpy.ndarray
        MTVV (m/s^2 for an acceleration), one value per trace.

    Raises
    ------
    {raises}
    """
    _, values = running_rms(data, name, weighting, window=window, dt=dt, discard=discard)
    return _per_trace(np.max(values, axis=-1))


@_doc
def vdv(data, name=None, weighting="Wk", *, dt=None, discard=0.0):
    """Fourth-power vibration dose value ``(integral a_w^4 dt)^(1/4)`` (ISO 2631-1, eq. 5).

    Parameters
    ----------
    {common}

    Returns
    -------
    float or numpy.ndarray
        VDV (m/s^1.75 for an acceleration), one value per trace.

    Raises
    ------
    {raises}
        Also if the VDV itself is beyond the float range (a signal near
        1e308 for seconds).

    Examples
    --------
    A 1 m/s^2 sine over 8 s has the unweighted VDV ``(3 * 8 / 8)^(1/4)``:

    >>> import numpy as np
    >>> from mrcontrol import vdv
    >>> t = np.arange(8001) * 1e-3
    >>> round(vdv(np.sin(2 * np.pi * 2.0 * t), weighting=None, dt=1e-3), 6)
    1.316074
    """
    time, values = apply_weighting(data, name, weighting, dt=dt, discard=discard)
    if time.size < 2:
        raise ValueError("the VDV needs at least two samples")
    scale, unit = _scaled(values)
    with np.errstate(over="ignore"):
        dose = scale[..., 0] * np.trapezoid(unit**4, time, axis=-1) ** 0.25
    if not np.all(np.isfinite(dose)):
        raise ValueError(f"data: the VDV of {name or 'the signal'!r} overflows the float range")
    return _per_trace(dose)


@_doc
def crest_factor(data, name=None, weighting="Wk", *, dt=None, discard=0.0):
    """Crest factor: peak of the weighted signal over its RMS (ISO 2631-1, 6.2.1).

    Above 9 the standard asks for the additional methods (:func:`mtvv`,
    :func:`vdv`) besides a_w.

    Parameters
    ----------
    {common}

    Returns
    -------
    float or numpy.ndarray
        The crest factor (dimensionless, >= 1), one value per trace.

    Raises
    ------
    {raises}
        Also if the weighted signal (of a trace) is identically zero: it has
        no crest factor.
    """
    _, values = apply_weighting(data, name, weighting, dt=dt, discard=discard)
    scale, unit = _scaled(values)       # peak over RMS = 1 / RMS of the scaled samples
    zero = np.flatnonzero(scale[..., 0] == 0)
    if zero.size:
        where = f" (trace {zero[0]})" if values.ndim > 1 else ""
        raise ValueError(f"data: the weighted signal{where} is identically zero; it has no "
                         "crest factor (peak / RMS)")
    return _per_trace(np.maximum(1.0 / np.sqrt(np.mean(unit**2, axis=-1)), 1.0))


def comfort_reaction(a_w):
    """Likely comfort reactions to an overall weighted acceleration (ISO 2631-1, Annex C).

    The standard's bands overlap (e.g. 0.5-0.63 m/s^2 is both "a little"
    and "fairly uncomfortable"), so every band that contains ``a_w`` is
    returned, in increasing order; band limits are inclusive below and
    exclusive above (:data:`COMFORT_REACTIONS`).

    Parameters
    ----------
    a_w : float or array_like
        Weighted RMS acceleration(s) (m/s^2), >= 0, e.g. from
        :func:`weighted_rms`.

    Returns
    -------
    tuple of str or list of tuple of str
        The labels for one value; a list with one tuple per value for an
        array.

    Raises
    ------
    ValueError
        If a value is negative or not finite.
    TypeError
        If ``a_w`` is not a number or an array of numbers.

    Examples
    --------
    >>> from mrcontrol.metrics import comfort_reaction
    >>> comfort_reaction(0.55)
    ('a little uncomfortable', 'fairly uncomfortable')
    """
    values = real_array(a_w, "a_w", low=0.0)
    labels = [tuple(label for low, high, label in COMFORT_REACTIONS if low <= v < high)
              for v in values.ravel()]
    return labels[0] if values.ndim == 0 else labels

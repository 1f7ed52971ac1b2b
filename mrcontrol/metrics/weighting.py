"""ISO 2631-1 frequency weightings as python-control systems, and their application.

A weighting is the cascade of ISO 2631-1 / ISO 8041 (``s = j 2 pi f``,
``w_i = 2 pi f_i``, ``Q_1 = Q_2 = 1/sqrt(2)``)::

    high-pass   s^2 / (s^2 + w1 s / Q1 + w1^2)              band limiting
    low-pass    w2^2 / (s^2 + w2 s / Q2 + w2^2)
    transition  K (1 + s/w3) / (1 + s/(Q4 w4) + (s/w4)^2)   acceleration-velocity
    step        (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)   upward step

with the parameters of :data:`ISO2631_PARAMETERS`; the step tends to 1 at
high frequency and to ``(f5/f6)^2`` at low frequency (its ``(w5/w6)^2``
factor; without it Wk would be twice too large).

Time histories are weighted by the bilinear transform of each section with
the frequency prewarped to the section's own natural frequency (the cascade
of second-order sections is run by :func:`scipy.signal.sosfilt`, so a batch
of traces is weighted in one call). The filter starts at rest.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.signal

from ..blocks.checks import choice, positive, real
from .basic import _scaled, signal

__all__ = ["ISO2631_PARAMETERS", "iso2631_weighting", "apply_weighting", "weighting_sos"]

_Q = 1.0 / math.sqrt(2.0)

#: ISO 2631-1 (master definition ISO 8041) weighting parameters, frequencies
#: in Hz (``inf`` where a section is absent), and the frequency range of the
#: weighting (``range``, Hz) over which the discretised filter is checked.
ISO2631_PARAMETERS = {
    "Wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63,
           "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91, "K": 1.0, "range": (0.5, 80.0),
           "use": "vertical (z) acceleration, seated, standing and recumbent"},
    "Wd": {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63,
           "f5": math.inf, "Q5": 1.0, "f6": math.inf, "Q6": 1.0, "K": 1.0,
           "range": (0.5, 80.0), "use": "horizontal (x, y) acceleration"},
    "Wf": {"f1": 0.08, "f2": 0.63, "f3": math.inf, "f4": 0.25, "Q4": 0.86,
           "f5": 0.0625, "Q5": 0.80, "f6": 0.1, "Q6": 0.80, "K": 1.0, "range": (0.1, 0.5),
           "use": "vertical acceleration, motion sickness"},
}

#: Largest deviation of the discretised weighting from the standard's, over
#: its frequency range, before :func:`apply_weighting` warns.
_DISCRETE_TOLERANCE = 0.02


def _sections(kind, band_limited):
    """Continuous sections ``(num, den)`` in ``s``, highest power first, monic den."""
    p = ISO2631_PARAMETERS[choice(kind, "weighting", tuple(ISO2631_PARAMETERS))]
    w = {key: 2.0 * math.pi * p[key] for key in ("f1", "f2", "f3", "f4", "f5", "f6")}
    sections = []
    if band_limited:
        w1, w2 = w["f1"], w["f2"]
        sections += [([1.0, 0.0, 0.0], [1.0, w1 / _Q, w1**2]),
                     ([w2**2], [1.0, w2 / _Q, w2**2])]
    w3, w4 = w["f3"], w["f4"]
    numerator = [p["K"] * w4**2 / w3, p["K"] * w4**2] if math.isfinite(w3) else [p["K"] * w4**2]
    sections.append((numerator, [1.0, w4 / p["Q4"], w4**2]))
    if math.isfinite(w["f5"]):
        w5, w6 = w["f5"], w["f6"]
        sections.append(([1.0, w5 / p["Q5"], w5**2], [1.0, w6 / p["Q6"], w6**2]))
    return sections


def iso2631_weighting(kind="Wk", *, band_limited=True):
    """ISO 2631-1 frequency weighting as a python-control transfer function.

    Parameters
    ----------
    kind : {"Wk", "Wd", "Wf"}, optional
        ``"Wk"`` vertical acceleration (seated, standing, recumbent; the
        default), ``"Wd"`` horizontal acceleration, ``"Wf"`` motion sickness.
    band_limited : bool, optional
        Include the band-limiting high-pass and low-pass (0.4-100 Hz for Wk
        and Wd, 0.08-0.63 Hz for Wf), as the standard's tables do; default
        ``True``.

    Returns
    -------
    control.TransferFunction
        Input ``"a"`` (acceleration, m/s^2), output ``"a_w"`` (weighted
        acceleration, m/s^2), named ``kind``; e.g. ``control.bode_plot(W)``.

    Raises
    ------
    ValueError
        If ``kind`` is not one of the weightings.

    Examples
    --------
    >>> import numpy as np
    >>> from mrcontrol.metrics import iso2631_weighting
    >>> W = iso2631_weighting("Wk")
    >>> round(float(abs(W(2j * np.pi * 4.0))), 3)
    0.967
    """
    if not isinstance(band_limited, bool):
        raise TypeError(f"band_limited must be True or False, got {band_limited!r}")
    choice(kind, "kind: weighting", tuple(ISO2631_PARAMETERS))
    num, den = np.array([1.0]), np.array([1.0])
    for b, a in _sections(kind, band_limited):
        num, den = np.polymul(num, b), np.polymul(den, a)
    return control.tf(num, den, inputs="a", outputs="a_w", name=kind)


def _weighting_sos(kind, fs):
    """Second-order sections of the weighting at sample rate ``fs`` (Hz)."""
    p = ISO2631_PARAMETERS[kind]
    if fs <= 2.0 * p["f2"]:
        raise ValueError(
            f"dt: sampling too coarse for weighting {kind}: its band limit f2 = {p['f2']:g} Hz "
            f"needs a sample rate above {2 * p['f2']:g} Hz (dt < {0.5 / p['f2']:.3g} s), "
            f"got {fs:.6g} Hz (dt = {1 / fs:.3g} s)")
    rows = []
    for b, a in _sections(kind, True):
        w0 = math.sqrt(a[-1])   # natural frequency of the section: prewarped exactly
        bz, az = scipy.signal.bilinear(b, a, fs=w0 / (2.0 * math.tan(w0 / (2.0 * fs))))
        bz = np.concatenate([np.zeros(3 - len(bz)), bz])
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    sos = np.array(rows)
    low, high = p["range"]
    check = np.geomspace(low, high, 25)
    check = check[check < 0.45 * fs]
    _, discrete = scipy.signal.sosfreqz(sos, worN=check, fs=fs)
    analog = np.abs(iso2631_weighting(kind)(2j * np.pi * check))
    error = np.abs(np.abs(discrete) / analog - 1.0)
    if error.max() > _DISCRETE_TOLERANCE:
        worst = check[np.argmax(error)]
        warnings.warn(
            f"sampling too coarse for weighting {kind} at {fs:.6g} Hz: the discretised filter "
            f"deviates {100 * error.max():.1f} % from the standard at {worst:.3g} Hz "
            f"(more than {100 * _DISCRETE_TOLERANCE:g} %); sample faster (1 kHz or more for "
            "Wk and Wd)", UserWarning, stacklevel=3)
    return sos


def weighting_sos(kind="Wk", fs=1000.0):
    """The discrete weighting :func:`apply_weighting` runs, as second-order sections.

    Parameters
    ----------
    kind : {"Wk", "Wd", "Wf"}, optional
        The weighting (default ``"Wk"``).
    fs : float, optional
        Sample rate (Hz), above ``2 f2`` (200 Hz for Wk and Wd); default 1 kHz.

    Returns
    -------
    numpy.ndarray, shape (n_sections, 6)
        :func:`scipy.signal.sosfilt` sections (e.g. for a state-space form
        with :func:`scipy.signal.sos2zpk` or a JAX filter).
    """
    return _weighting_sos(choice(kind, "kind: weighting", tuple(ISO2631_PARAMETERS)),
                          positive(fs, "fs"))


def apply_weighting(data, name=None, weighting="Wk", *, dt=None, discard=0.0):
    """Frequency-weight a time history with an ISO 2631-1 weighting.

    The weighting (with its band limiting) is discretised by the bilinear
    transform, prewarped section by section, and run as second-order
    sections (:func:`scipy.signal.sosfilt`) along time; every trace of a
    multi-trace response is weighted in the same call.

    **Start-up transients.** The filter starts at rest (zero state), which is
    exact for a signal that was zero before its first sample, e.g. a
    simulation that starts at rest. For a signal that does not, the filter's
    transient (about 1.5 s for the 0.4 Hz high-pass of Wk and Wd, 8 s for
    Wf) biases the first seconds: drop them with ``discard``.

    Parameters
    ----------
    data : control.TimeResponseData or array_like
        A response (single or multi-trace), or plain samples (then ``dt``
        is required). Sampling must be uniform.
    name : str, optional
        Signal in the response, e.g. ``"a_p"`` (m/s^2).
    weighting : {"Wk", "Wd", "Wf"} or None, optional
        The weighting (default ``"Wk"``); ``None`` returns the signal
        unweighted (with ``discard`` applied).
    dt : float, optional
        Sample period (s) of plain samples; taken from the response
        otherwise.
    discard : float, optional
        Seconds dropped from the start of the *weighted* signal (the filter
        still runs over them), default 0.

    Returns
    -------
    time : numpy.ndarray
        Sample times (s) of the kept samples (from 0 for plain samples).
    weighted : numpy.ndarray
        Weighted samples, shape ``(n_times,)`` or ``(n_traces, n_times)``.

    Raises
    ------
    ValueError
        If the weighting is unknown; if the signal is shorter than one
        period of the weighting's lower band limit ``1/f1`` (2.5 s for Wk and
        Wd, 12.5 s for Wf: the high-pass has not acted before); if the
        sampling is not uniform, or too coarse for the upper band limit (the
        sample rate must exceed ``2 f2``, 200 Hz for Wk and Wd); if
        ``discard`` leaves no sample.

    Warns
    -----
    UserWarning
        If the sample rate is above ``2 f2`` but the discretised weighting
        deviates more than 2 % from the standard's inside its frequency range
        (below about 800 Hz for Wk and Wd).
    """
    time, values = signal(data, name)
    if time is None:
        if dt is None:
            raise ValueError("dt (the sample period, s) is required when data are plain "
                             "samples")
        dt = positive(dt, "dt")
        with np.errstate(over="ignore"):
            time = np.arange(values.shape[-1]) * dt
        if not np.isfinite(time[-1]):
            raise ValueError(f"dt = {dt!r} s: the {time.size} samples last longer than the "
                             "float range")
    elif dt is not None:
        raise ValueError("dt is taken from the response; pass it only when data are plain "
                         "samples")
    discard = real(discard, "discard", low=0.0)
    if weighting is not None:
        choice(weighting, "weighting", tuple(ISO2631_PARAMETERS))
        if time.size < 2:
            raise ValueError("the signal needs at least two samples to be weighted")
        steps = np.diff(time)
        if not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0):
            raise ValueError("the signal must be uniformly sampled to be weighted")
        needed = 1.0 / ISO2631_PARAMETERS[weighting]["f1"]
        lasting = time[-1] - time[0] + steps[0]
        if lasting < needed * (1.0 - 1e-9):
            raise ValueError(
                f"the signal lasts {lasting:.4g} s, shorter than weighting {weighting} needs: "
                f"at least {needed:g} s, one period of its lower band limit "
                f"f1 = {ISO2631_PARAMETERS[weighting]['f1']:g} Hz")
        sos = _weighting_sos(weighting, 1.0 / steps[0])
        # The filter is linear: run it on samples scaled by their peak, so that
        # its states neither overflow nor underflow, and scale back.
        scale, unit = _scaled(values)
        with np.errstate(over="ignore"):
            values = scipy.signal.sosfilt(sos, unit, axis=-1) * scale
        if not np.all(np.isfinite(values)):
            raise ValueError(f"data: the {weighting}-weighted signal overflows the float range")
    keep = time >= time[0] + discard - 1e-9 * max(discard, 1.0)
    if not keep.any():
        raise ValueError(f"discard = {discard:g} s leaves no sample of the signal")
    return time[keep], values[..., keep]

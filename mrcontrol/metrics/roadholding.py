"""Road-holding and damper measures: dynamic tyre load, tyre lift-off, dissipated power.

The plant's ``tyre_force`` is the *dynamic* tyre force ``k_t (x_r - x_us)``
(positive in compression) about the static load ``(m_p + m_s + m_us) g``;
the tyre leaves the road where the total load ``static_load + tyre_force``
would be negative, i.e. where ``tyre_force <= -static_load``. Suspension
travel and damper force peaks are :func:`mrcontrol.rms` and
:func:`mrcontrol.peak` of ``suspension_travel`` and ``F_MR`` (registered as
``"travel_rms"``, ``"travel_peak"`` and ``"force_peak"``).

All measures accept a single response (they return a float) or a
multi-trace one (one value per trace).
"""

from __future__ import annotations

import numpy as np

from ..blocks.checks import positive
from ..model.params import QuarterCarParams
from .basic import _per_trace, _time_mean, _window, rms, signal

__all__ = ["static_tyre_load", "tyre_load_ratio", "tyre_off_ground_time", "damper_power"]


def static_tyre_load(params=None, static_load=None):
    """Static tyre load (N) of a car, or a given value checked.

    Parameters
    ----------
    params : QuarterCarParams, optional
        The car; the paper's by default. Its load is ``(m_p + m_s + m_us) g``.
    static_load : float, optional
        The load itself (N), > 0; overrides ``params`` (give one, not both).

    Returns
    -------
    float
        The static load (N).

    Raises
    ------
    ValueError
        If both are given or ``static_load`` is not > 0.
    TypeError
        If ``params`` is not a :class:`mrcontrol.QuarterCarParams`.
    """
    if static_load is not None:
        if params is not None:
            raise ValueError("give params or static_load, not both")
        return positive(static_load, "static_load")
    if params is None:
        params = QuarterCarParams()
    if not isinstance(params, QuarterCarParams):
        raise TypeError(f"params must be a QuarterCarParams, got {type(params).__name__}")
    return float(params.static_load)


def tyre_load_ratio(data, *, params=None, static_load=None, name="tyre_force", t_range=None):
    """RMS of the dynamic tyre load relative to the static load.

    Parameters
    ----------
    data : control.TimeResponseData
        A response with the dynamic tyre force (single or multi-trace).
    params : QuarterCarParams, optional
        Car whose static load is used; the paper's by default.
    static_load : float, optional
        Static load (N), instead of ``params``.
    name : str, optional
        Signal of the dynamic tyre force (N), default ``"tyre_force"``.
    t_range : (float, float), optional
        Time window (s); the whole response by default.

    Returns
    -------
    float or numpy.ndarray
        ``rms(tyre_force) / static_load`` (dimensionless), one per trace.

    Raises
    ------
    ValueError
        If the signal is missing, or as :func:`static_tyre_load`.
    """
    load = static_tyre_load(params, static_load)
    return _per_trace(np.asarray(rms(data, name, t_range=t_range)) / load)


def tyre_off_ground_time(data, *, params=None, static_load=None, name="tyre_force"):
    """Time (s) during which the tyre is off the ground.

    The tyre is off the ground where ``tyre_force <= -static_load``. The
    time is that of the linear interpolation of the samples, so a short
    lift-off between two samples is not rounded to whole sample periods.
    The plant's linear tyre keeps pulling the wheel when it is off the
    ground: a non-zero value says that the linear model's tyre force is not
    physical there.

    Parameters
    ----------
    data : control.TimeResponseData
        A response with the dynamic tyre force (single or multi-trace).
    params : QuarterCarParams, optional
        Car whose static load is used; the paper's by default.
    static_load : float, optional
        Static load (N), instead of ``params``.
    name : str, optional
        Signal of the dynamic tyre force (N), default ``"tyre_force"``.

    Returns
    -------
    float or numpy.ndarray
        Time off the ground (s), one value per trace.

    Raises
    ------
    ValueError
        If the response has no time vector or the signal is missing.

    Examples
    --------
    >>> import control, numpy as np
    >>> from mrcontrol.metrics import tyre_off_ground_time
    >>> t = np.array([0.0, 1.0, 2.0])
    >>> resp = control.TimeResponseData(t, [0.0, -2000.0, 0.0], output_labels=["tyre_force"],
    ...                                 issiso=False)
    >>> tyre_off_ground_time(resp, static_load=1000.0)
    1.0
    """
    load = static_tyre_load(params, static_load)
    time, values = signal(data, name)
    if time is None:
        raise ValueError("data must be a time response for tyre_off_ground_time, not plain "
                         "samples")
    lift = -(values + load)             # >= 0 where the tyre is off the ground
    start, end = lift[..., :-1], lift[..., 1:]
    steps = np.diff(time)
    both = (start >= 0) & (end >= 0)
    cross = (start >= 0) != (end >= 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        part = np.where(cross, np.maximum(start, end) / np.abs(end - start), 0.0)
    return _per_trace(np.sum(steps * np.where(both, 1.0, part), axis=-1))


def damper_power(data, *, force="F_MR", velocity="v_rel", t_range=None):
    """Mean power dissipated by the damper, ``mean(F_MR * v_rel)`` (W).

    ``F_MR`` resists extension (positive when ``v_rel > 0``), so the power
    of a dissipative damper is positive. The basal damper ``c_s`` is not
    included (pass another signal pair for it).

    Parameters
    ----------
    data : control.TimeResponseData
        A closed-loop response with both signals (single or multi-trace).
    force : str, optional
        Damper force signal (N), default ``"F_MR"``.
    velocity : str, optional
        Piston velocity signal (m/s), default ``"v_rel"``.
    t_range : (float, float), optional
        Time window (s); the whole response by default.

    Returns
    -------
    float or numpy.ndarray
        Mean dissipated power (W), one value per trace.

    Raises
    ------
    ValueError
        If a signal is missing (the message lists the available ones).
    """
    time, f = _window(*signal(data, force), t_range)
    _, v = _window(*signal(data, velocity), t_range)
    with np.errstate(over="ignore", invalid="ignore"):
        power = _per_trace(_time_mean(time, f * v))
    if not np.all(np.isfinite(power)):
        raise ValueError(f"data: the power {force!r} x {velocity!r} overflows the float range")
    return power

"""Road-holding and damper measures: dynamic tyre load, tyre lift-off, dissipated power.

The plant's ``tyre_force`` is the *dynamic* tyre force ``k_t (x_r - x_us)``
(positive in compression) about the static load ``(m_p + m_s + m_us) g``;
the tyre leaves the road where the total load ``static_load + tyre_force``
would be negative, i.e. where ``tyre_force <= -static_load``. Suspension
travel and damper force are measured by name with the registry's
``"rms:suspension_travel"``, ``"peak:suspension_travel"`` and ``"peak:F_MR"``.

The static load comes from the plant's declared parameters, by name: the
masses ``plant_m_p``, ``plant_m_s`` and ``plant_m_us`` of a python-control
parameter dict (``params=``), else of the response itself (``response.params``,
the parameters it was simulated with: a batch over masses gets one load per
trace), over those of ``car`` (the paper's by default).

All measures accept a single response (they return a float) or a
multi-trace one (one value per trace).
"""

from __future__ import annotations

import numpy as np

from ..blocks.checks import positive, real_array
from ..model.params import GRAVITY, QuarterCarParams
from .basic import _per_trace, _scaled, _time_mean, _window, rms, signal

__all__ = ["static_tyre_load", "tyre_load_ratio", "tyre_off_ground_time", "damper_power"]


#: The plant's declared mass parameters that carry the static tyre load.
_MASSES = ("plant_m_p", "plant_m_s", "plant_m_us")


def static_tyre_load(car=None, static_load=None, *, params=None):
    """Static tyre load (N) of a car, or a given value checked.

    Parameters
    ----------
    car : QuarterCarParams, optional
        The car; the paper's by default. Its load is ``(m_p + m_s + m_us) g``.
    static_load : float, optional
        The load itself (N), > 0; overrides ``car`` and ``params`` (give one).
    params : dict, optional
        python-control parameters (e.g. ``loop.params`` or a response's
        ``params``): the plant masses ``plant_m_p``, ``plant_m_s`` and
        ``plant_m_us`` found there replace those of ``car``; an array of
        masses gives one load per scenario.

    Returns
    -------
    float or numpy.ndarray
        The static load (N), one per scenario for array-valued masses.

    Raises
    ------
    ValueError
        If ``static_load`` is given with ``car`` or ``params``, or a load or
        mass is not > 0.
    TypeError
        If ``car`` is not a :class:`mrcontrol.QuarterCarParams` or ``params``
        not a dict.
    """
    if static_load is not None:
        if car is not None or params is not None:
            raise ValueError("give car (or params) or static_load, not both")
        return positive(static_load, "static_load")
    if car is None:
        car = QuarterCarParams()
    if not isinstance(car, QuarterCarParams):
        raise TypeError(f"car must be a QuarterCarParams, got {type(car).__name__}")
    if params is not None and not isinstance(params, dict):
        raise TypeError(f"params must be a dict of python-control parameters, got "
                        f"{type(params).__name__}")
    masses = {k: real_array(params[k], f"params[{k!r}]", low=0.0, low_open=True)
              for k in _MASSES if params and k in params}
    total = sum(masses.get(k, getattr(car, k[len("plant_"):])) for k in _MASSES)
    exact = np.asarray(total, dtype=float) * GRAVITY
    # Rounded to 1e-9 N as QuarterCarParams.static_load, unless that leaves nothing.
    load = np.where(np.round(exact, 9) > 0, np.round(exact, 9), exact)
    if np.any(load <= 0):
        raise ValueError(f"the masses (total {np.min(total):.3g} kg) give a static load that "
                         "underflows the float range; the masses must be larger")
    return float(load) if load.ndim == 0 else load


def _load(data, car, params, static_load):
    """The static load of ``data``: given, from ``params``, or from the response's own."""
    if static_load is None and params is None:
        params = getattr(data, "params", None) or None
        if params is not None and not isinstance(params, dict):
            params = None
    return static_tyre_load(car, static_load, params=params)


def tyre_load_ratio(data, *, car=None, params=None, static_load=None, name="tyre_force",
                    t_range=None):
    """RMS of the dynamic tyre load relative to the static load.

    Parameters
    ----------
    data : control.TimeResponseData
        A response with the dynamic tyre force (single or multi-trace).
    car : QuarterCarParams, optional
        Car whose static load is used; the paper's by default.
    params : dict, optional
        python-control parameters whose plant masses replace the car's
        (:func:`static_tyre_load`); by default those the response records.
    static_load : float, optional
        Static load (N), instead of ``car`` and ``params``.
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
        If the signal is missing, the static load is so small that the
        ratio leaves the float range, or as :func:`static_tyre_load`.
    """
    load = _load(data, car, params, static_load)
    with np.errstate(over="ignore", divide="ignore"):
        ratio = np.asarray(rms(data, name, t_range=t_range)) / load
    if not np.all(np.isfinite(ratio)):
        raise ValueError(f"static_load: the static load ({np.min(load):.3g} N) is too small "
                         f"for the RMS tyre force of {name!r}: their ratio overflows the "
                         "float range")
    return _per_trace(ratio)


def tyre_off_ground_time(data, *, car=None, params=None, static_load=None, name="tyre_force"):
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
    car : QuarterCarParams, optional
        Car whose static load is used; the paper's by default.
    params : dict, optional
        python-control parameters whose plant masses replace the car's
        (:func:`static_tyre_load`); by default those the response records.
    static_load : float, optional
        Static load (N), instead of ``car`` and ``params``.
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
    load = _load(data, car, params, static_load)
    time, values = signal(data, name)
    if time is None:
        raise ValueError("data must be a time response for tyre_off_ground_time, not plain "
                         "samples")
    load = np.asarray(load)[..., np.newaxis] if np.ndim(load) else load    # per trace
    lift = -(0.5 * values + 0.5 * load)     # >= 0 off the ground; halves cannot overflow
    start, end = lift[..., :-1], lift[..., 1:]
    steps = np.diff(time)
    both = (start >= 0) & (end >= 0)
    cross = (start >= 0) != (end >= 0)
    # Where the sign changes, the share of the step above zero is a / (a + |b|),
    # both scaled by the larger, so that the sum cannot overflow.
    top = np.maximum(np.abs(start), np.abs(end))
    with np.errstate(invalid="ignore", divide="ignore"):
        a, b = np.maximum(start, end) / top, -np.minimum(start, end) / top
        part = np.where(cross, a / (a + b), 0.0)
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
    (f_scale, f), (v_scale, v) = _scaled(f), _scaled(v)      # no product under- or overflows
    with np.errstate(over="ignore", invalid="ignore"):
        power = _per_trace(f_scale[..., 0] * (v_scale[..., 0] * _time_mean(time, f * v)))
    if not np.all(np.isfinite(power)):
        raise ValueError(f"data: the power {force!r} x {velocity!r} overflows the float range")
    return power

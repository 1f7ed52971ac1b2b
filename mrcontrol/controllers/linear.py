"""Linear feedback laws made semi-active: PID and clipped-optimal LQR.

Both ask for a damper force ``F_desired`` (N, ``F_MR`` convention); the
closed loop's inverse damper model clips it to what the damper can give at
the current piston velocity (Dyke et al.'s clipped-optimal idea with a
continuous current instead of on-off). :func:`lqr_controller` also offers
Dyke's original on-off rule on the measured damper force.

References
----------
.. [1] S. J. Dyke, B. F. Spencer Jr., M. K. Sain, J. D. Carlson, "Modeling
   and control of magnetorheological dampers for seismic response
   reduction", Smart Mater. Struct. 5, 1996.
"""

from __future__ import annotations

from functools import partial

import control
import numpy as np

from ..blocks.checks import choice, real_array
from ..blocks.declaration import ParameterKeys, make_block, namespace
from ..model.params import QuarterCarParams
from ..model.plant import passive_statespace
from ..model.signals import SENSOR_SIGNALS, check_signal_names
from ._block import check_value, rebuilt, static_controller
from .semiactive import _CURRENT_RANGES, _switch

__all__ = ["pid_controller", "lqr_gains", "lqr_controller", "LQR_STATE_SIGNALS", "DYKE_STEP"]

#: Fixed step (s) the engines use for Dyke's on-off rule: the rule chatters on
#: the measured force, and the sprung-acceleration RMS of the paper's bump is
#: within 0.5 % only from about 0.15 ms down (``benchmarks/engine_accuracy.py``).
DYKE_STEP = 1.25e-4

#: Measured signals the LQR state feedback uses, in the order of its state
#: ``z = [x_p - x_s, x_s - x_us, x_us - x_r, v_p, v_s, v_us]`` (the tyre
#: deflection is read from ``tyre_force = -k_t (x_us - x_r)``).
LQR_STATE_SIGNALS = ("seat_travel", "suspension_travel", "tyre_force", "v_p", "v_s", "v_us")


def pid_controller(signal="v_s", kp=3000.0, ki=0.0, kd=0.0, derivative_tau=2e-3,
                   name="controller"):
    """PID on one measured signal, producing a desired damper force.

    ``F_desired = kp e + ki integral(e) + kd de/dt`` with ``e`` the measured
    signal (set point zero) and the derivative filtered as
    ``s / (1 + derivative_tau s)``. With ``signal="v_s"`` and ``kp > 0`` this
    is a skyhook-like law (the damper force ``c v_s`` pushes the body with
    ``-c v_s``).

    Parameters
    ----------
    signal : str, optional
        Measured signal (one of :data:`mrcontrol.model.SENSOR_SIGNALS`); default
        ``"v_s"``.
    kp, ki, kd : float, optional
        Gains in N per unit of the signal (per unit s, per unit / s).
    derivative_tau : float, optional
        Derivative filter time constant (s), > 0; default 2 ms.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``signal``, output ``F_desired``, states ``integral`` and
        ``filtered`` (the lagged signal used for the derivative); parameters
        ``{name}_kp``, ``{name}_ki``, ``{name}_kd``. While the input is NaN
        or infinite (a dead sensor) the output is NaN, an invalid command
        for :func:`mrcontrol.failsafe`, and both states are frozen, so the
        controller recovers with the sensor.
    """
    if not isinstance(signal, str):             # one signal, not a list of them
        raise TypeError(f"signal must be one signal name (a str), got {signal!r}")
    check_signal_names(signal, SENSOR_SIGNALS, "signal")
    gains = {"kp": check_value(kp, "kp"), "ki": check_value(ki, "ki"),
             "kd": check_value(kd, "kd")}
    tau = check_value(derivative_tau, "derivative_tau", low=0.0, low_open=True)
    keys = ParameterKeys(name, gains)
    return make_block(
        partial(_pid_rates, tau), partial(_pid_force, tau, keys), inputs=[signal],
        outputs=["F_desired"], states=["integral", "filtered"], name=name, params=keys,
        feedthrough={"F_desired": (signal,)},
        rebuild=partial(rebuilt, pid_controller, {"signal": signal, **gains,
                                                  "derivative_tau": tau}),
        key=("pid", signal, tau), max_step=tau)


def _pid_rates(tau, t, x, u, params):
    xp = namespace(x, u)
    valid = xp.isfinite(u[0])            # a dead sensor freezes the states
    e = xp.where(valid, u[0], 0.0)
    rates = (xp.where(valid, e, 0.0), xp.where(valid, (e - x[1]) / tau, 0.0))
    return xp.stack(xp.broadcast_arrays(*rates))


def _pid_force(tau, keys, t, x, u, params):
    xp = namespace(x, u)
    g = keys.values(params)
    e = u[0]
    force = g["kp"] * e + g["ki"] * x[0] + g["kd"] * (e - x[1]) / tau
    return xp.stack([force])


def _deflection_model(car):
    """Passive model in the coordinates ``z`` of :data:`LQR_STATE_SIGNALS`."""
    sys = passive_statespace(car)
    transform = np.eye(6)
    transform[0, 1] = transform[1, 2] = -1.0     # x_p - x_s, x_s - x_us
    inverse = np.linalg.inv(transform)
    a_z = transform @ sys.A @ inverse
    b_z = transform @ sys.B[:, [1]]               # the damper force input
    return sys, transform, inverse, a_z, b_z


def lqr_gains(car=None, *, seat_acceleration=1.0, suspension_travel=0.0, tyre_load=0.0,
              force=1e-7):
    """LQR state-feedback gains for an active damper force, from :func:`control.lqr`.

    Minimises ``integral(q_a a_p^2 + q_s (x_s - x_us)^2 + q_t (x_us - x_r)^2
    + r F^2) dt`` on the linear passive model with the damper force as the
    input (the road is a disturbance), in the deflection coordinates of
    :data:`LQR_STATE_SIGNALS`, where the static equilibrium on any constant
    road is the origin.

    Parameters
    ----------
    car : QuarterCarParams, optional
        Plant parameters; the paper's values by default.
    seat_acceleration, suspension_travel, tyre_load : float, optional
        Weights ``q_a`` (per (m/s^2)^2), ``q_s`` and ``q_t`` (per m^2), >= 0.
    force : float, optional
        Weight ``r`` of the force (per N^2), > 0.

    Returns
    -------
    numpy.ndarray, shape (6,)
        Gains ``K`` of ``F_MR = -K z``.
    """
    weights = [check_value(seat_acceleration, "seat_acceleration", low=0.0),
               check_value(suspension_travel, "suspension_travel", low=0.0),
               check_value(tyre_load, "tyre_load", low=0.0)]
    r = check_value(force, "force", low=0.0, low_open=True)
    sys, _, inverse, a_z, b_z = _deflection_model(QuarterCarParams.coerce(car, "car"))
    index = [sys.output_labels.index(s) for s in ("a_p", "suspension_travel")]
    c_y = np.vstack([sys.C[index] @ inverse, np.eye(6)[2]])
    d_y = np.vstack([sys.D[index][:, [1]], [[0.0]]])
    q_y = np.diag(weights)
    q = c_y.T @ q_y @ c_y
    n = c_y.T @ q_y @ d_y
    rr = np.array([[r]]) + d_y.T @ q_y @ d_y
    failure = ("the weights seat_acceleration, suspension_travel, tyre_load and force = "
               f"{[*weights, r]} give no finite LQR solution; use weights of comparable "
               "magnitude")
    try:
        with np.errstate(all="ignore"):
            gains, _, _ = control.lqr(a_z, b_z, q, rr, n)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError, control.ControlArgument):
        raise ValueError(failure) from None
    gains = np.asarray(gains, dtype=float).ravel()
    if not np.all(np.isfinite(gains)):
        raise ValueError(failure)
    return gains


def lqr_controller(car=None, gains=None, *, mode="inverse", i_max=2.0, width=1e5,
                   name="controller", **weights):
    """Clipped-optimal LQR: the active optimum, clipped to what the damper can give.

    Parameters
    ----------
    car : QuarterCarParams, optional
        Plant parameters for the design; the paper's values by default.
    gains : array_like, shape (6,), optional
        State-feedback gains; :func:`lqr_gains` with ``weights`` by default.
    mode : {"inverse", "dyke"}, optional
        ``"inverse"`` (default): output ``F_desired = -K z``, which the
        closed loop's inverse model turns into the nearest achievable
        current. ``"dyke"``: Dyke et al.'s on-off rule, ``i_max`` when
        ``(F_c - F_MR) F_MR > 0`` with the measured damper force ``F_MR``,
        else 0.
    i_max : float, optional
        Current of the "on" state in ``"dyke"`` mode (A).
    width : float, optional
        Switching width of ``"dyke"`` mode on ``(F_c - F_MR) F_MR`` (N^2),
        >= 0; default 1e5, about (300 N)^2 (see :mod:`mrcontrol.controllers.semiactive`).
    name : str, optional
        Block name.
    **weights
        Passed to :func:`lqr_gains`.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs :data:`LQR_STATE_SIGNALS` (plus ``F_MR`` in ``"dyke"``
        mode); output ``F_desired`` or ``i_cmd``.
    """
    p = QuarterCarParams.coerce(car, "car")
    choice(mode, "mode", ("inverse", "dyke"))
    k = lqr_gains(p, **weights) if gains is None else real_array(gains, "gains").ravel()
    if k.shape != (6,):
        raise ValueError(f"gains must be 6 finite numbers, got {gains!r}")
    k_t = p.k_t
    # Plain floats: a numpy scalar times a JAX tracer would not stay traced.
    k = tuple(float(g) for g in k)

    common = {"factory": lqr_controller, "key": (mode, k, k_t)}
    if mode == "inverse":
        return static_controller(partial(_lqr_force, k, k_t), LQR_STATE_SIGNALS, "F_desired",
                                 {}, name, arguments={"car": p, "gains": k}, ranges={},
                                 **common)
    if mode == "dyke":
        currents = {"i_min": 0.0, "i_max": check_value(i_max, "i_max", low=0.0, low_open=True),
                    "width": check_value(width, "width", low=0.0)}
        return static_controller(
            partial(_dyke_current, k, k_t), [*LQR_STATE_SIGNALS, "F_MR"], "i_cmd", currents,
            name,
            arguments={"car": p, "gains": k, "mode": mode, "i_max": currents["i_max"],
                       "width": currents["width"]}, ranges=_CURRENT_RANGES,
            max_step=DYKE_STEP, **common)
    raise ValueError(f"mode must be 'inverse' or 'dyke', got {mode!r}")


def _lqr_desired(k, k_t, s):
    """The active optimum ``-K z`` from the measured signals."""
    z = [s["seat_travel"], s["suspension_travel"], -s["tyre_force"] / k_t,
         s["v_p"], s["v_s"], s["v_us"]]
    return -sum(gain * value for gain, value in zip(k, z))


def _lqr_force(k, k_t, s, p):
    return _lqr_desired(k, k_t, s)


def _dyke_current(k, k_t, s, p):
    f = s["F_MR"]
    return _switch((_lqr_desired(k, k_t, s) - f) * f, p, exact_on_zero=False)

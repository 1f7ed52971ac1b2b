"""The 3-DOF quarter car with passenger seat as a python-control block.

The equations of motion are the paper's eqs. (5)-(7)::

    m_p x_p''  = -k_p (x_p - x_s) - c_p (x_p' - x_s')
    m_s x_s''  =  k_p (x_p - x_s) + c_p (x_p' - x_s')
                - k_s (x_s - x_us) - c_s (x_s' - x_us') - F_MR
    m_us x_us'' = k_s (x_s - x_us) + c_s (x_s' - x_us') + F_MR
                - k_t (x_us - x_r)

Displacements are measured upward from static equilibrium. ``F_MR`` is the
controllable damper force, positive when it resists extension (piston
velocity ``v_rel = x_s' - x_us' > 0``): it pulls the body down and the wheel
up, exactly like the passive term ``c_s v_rel``.

The model functions :func:`plant_dynamics` and :func:`plant_outputs` are
written once and broadcast over a trailing batch axis, so that the same code
serves a single python-control simulation and a batch of thousands of
scenarios.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np

from .params import QuarterCarParams

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "SIGNAL_DESCRIPTIONS",
    "quarter_car",
    "plant_dynamics",
    "plant_outputs",
    "passive_statespace",
    "check_signal_names",
]

#: Plant state names (displacements in m, velocities in m/s).
STATE_NAMES = ("x_p", "x_s", "x_us", "v_p", "v_s", "v_us")

#: Plant input names: road profile (m) and damper force (N).
INPUT_NAMES = ("x_r", "F_MR")

#: Plant output names, in order.
OUTPUT_NAMES = (
    "x_p", "x_s", "x_us",
    "v_p", "v_s", "v_us",
    "a_p", "a_s", "a_us",
    "v_rel", "a_rel",
    "suspension_travel", "seat_travel", "tyre_force",
)

#: Meaning and SI unit of every plant signal.
SIGNAL_DESCRIPTIONS = {
    "x_r": ("road profile height under the tyre", "m"),
    "F_MR": ("controllable damper force, positive resisting extension", "N"),
    "x_p": ("seat (passenger) displacement", "m"),
    "x_s": ("sprung mass (body) displacement", "m"),
    "x_us": ("unsprung mass (wheel) displacement", "m"),
    "v_p": ("seat velocity", "m/s"),
    "v_s": ("sprung mass velocity", "m/s"),
    "v_us": ("unsprung mass velocity", "m/s"),
    "a_p": ("seat acceleration", "m/s^2"),
    "a_s": ("sprung mass acceleration", "m/s^2"),
    "a_us": ("unsprung mass acceleration", "m/s^2"),
    "v_rel": ("piston (relative) velocity v_s - v_us, positive in extension", "m/s"),
    "a_rel": ("piston acceleration a_s - a_us", "m/s^2"),
    "suspension_travel": ("suspension deflection x_s - x_us", "m"),
    "seat_travel": ("seat deflection x_p - x_s", "m"),
    "tyre_force": ("dynamic tyre force k_t (x_r - x_us), positive in compression", "N"),
}

_FIELDS = tuple(f.name for f in dataclasses.fields(QuarterCarParams))


def _resolve_params(params):
    if params is None:
        return QuarterCarParams()
    if isinstance(params, QuarterCarParams):
        return params
    if isinstance(params, dict):
        return QuarterCarParams(**params)
    raise TypeError(
        "params must be a QuarterCarParams, a dict of its fields or None, "
        f"got {type(params).__name__}")


def _accelerations(x, u, p):
    x_p, x_s, x_us, v_p, v_s, v_us = x
    x_r, f_mr = u
    seat_force = p.k_p * (x_p - x_s) + p.c_p * (v_p - v_s)
    suspension_force = p.k_s * (x_s - x_us) + p.c_s * (v_s - v_us)
    a_p = -seat_force / p.m_p
    a_s = (seat_force - suspension_force - f_mr) / p.m_s
    a_us = (suspension_force + f_mr - p.k_t * (x_us - x_r)) / p.m_us
    return a_p, a_s, a_us


def _stack(values):
    return np.stack(np.broadcast_arrays(*values))


def plant_dynamics(x, u, params):
    """State derivative of the quarter car (paper eqs. 5-7).

    Parameters
    ----------
    x : array_like, shape (6,) or (6, N)
        States ``x_p, x_s, x_us, v_p, v_s, v_us`` (m, m/s).
    u : array_like, shape (2,) or (2, N)
        Inputs ``x_r`` (m) and ``F_MR`` (N). A 1-D input broadcasts over a
        batch of states.
    params : QuarterCarParams
        Plant parameters.

    Returns
    -------
    numpy.ndarray, shape (6,) or (6, N)
        ``[v_p, v_s, v_us, a_p, a_s, a_us]``.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    a_p, a_s, a_us = _accelerations(x, u, params)
    return _stack((x[3], x[4], x[5], a_p, a_s, a_us))


def plant_outputs(x, u, params):
    """Named outputs of the quarter car, in the order of :data:`OUTPUT_NAMES`.

    Parameters
    ----------
    x : array_like, shape (6,) or (6, N)
        States ``x_p, x_s, x_us, v_p, v_s, v_us``.
    u : array_like, shape (2,) or (2, N)
        Inputs ``x_r`` and ``F_MR``.
    params : QuarterCarParams
        Plant parameters.

    Returns
    -------
    numpy.ndarray, shape (14,) or (14, N)
        Displacements, velocities and accelerations of seat, body and wheel,
        piston velocity and acceleration, suspension travel ``x_s - x_us``,
        seat travel ``x_p - x_s`` and dynamic tyre force
        ``k_t (x_r - x_us)``.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    x_p, x_s, x_us, v_p, v_s, v_us = x
    a_p, a_s, a_us = _accelerations(x, u, params)
    return _stack((
        x_p, x_s, x_us, v_p, v_s, v_us, a_p, a_s, a_us,
        v_s - v_us, a_s - a_us, x_s - x_us, x_p - x_s,
        params.k_t * (u[0] - x_us),
    ))


def quarter_car(params=None, name="plant"):
    """Quarter car with passenger seat as a :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    params : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.
    name : str, optional
        System name, ``"plant"`` by default. It also prefixes the block's
        parameter names (``"plant_m_p"``, ...), so that ``interconnect``,
        which merges every block's ``params`` into one dictionary, never
        confuses them with another block's.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x_r`` (m) and ``F_MR`` (N); states ``x_p, x_s, x_us, v_p,
        v_s, v_us``; outputs :data:`OUTPUT_NAMES`. The parameters can be
        changed per simulation, e.g. ``params={"plant_c_s": 1500.0}``.

    Raises
    ------
    ValueError, TypeError
        If a parameter is invalid or ``name`` is not a non-empty string.

    Examples
    --------
    >>> import mrcontrol
    >>> car = mrcontrol.quarter_car()
    >>> car.input_labels
    ['x_r', 'F_MR']
    >>> car.params['plant_k_t']
    180000.0
    """
    p = _resolve_params(params)
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty string, got {name!r}")
    prefix = f"{name}_"
    keys = {field: prefix + field for field in _FIELDS}
    block_params = {keys[field]: value for field, value in p.as_dict().items()}

    def bound(params):
        # Fast path: the block's own values, untouched, are already valid.
        values = {field: params.get(key, block_params[key]) for field, key in keys.items()}
        if all(values[field] == block_params[keys[field]] for field in _FIELDS):
            return p
        return QuarterCarParams(**values)

    def updfcn(t, x, u, params):
        return plant_dynamics(x, u, bound(params))

    def outfcn(t, x, u, params):
        return plant_outputs(x, u, bound(params))

    return control.nlsys(
        updfcn, outfcn, inputs=list(INPUT_NAMES), states=list(STATE_NAMES),
        outputs=list(OUTPUT_NAMES), name=name, params=block_params)


def passive_statespace(params=None, name="plant"):
    """Linear state-space model of the quarter car, built analytically.

    With ``F_MR`` as an input the model is exact: the plant itself is
    linear, only the damper makes the closed loop nonlinear. Setting
    ``F_MR = 0`` gives the passive car (basal damping ``c_s`` only).

    Parameters
    ----------
    params : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace
        Same state, input and output names as :func:`quarter_car`.

    Examples
    --------
    >>> import mrcontrol
    >>> sys = mrcontrol.passive_statespace()
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (6, 2, 14)
    """
    p = _resolve_params(params)
    mass = np.diag([p.m_p, p.m_s, p.m_us])
    stiffness = np.array([
        [p.k_p, -p.k_p, 0.0],
        [-p.k_p, p.k_p + p.k_s, -p.k_s],
        [0.0, -p.k_s, p.k_s + p.k_t],
    ])
    damping = np.array([
        [p.c_p, -p.c_p, 0.0],
        [-p.c_p, p.c_p + p.c_s, -p.c_s],
        [0.0, -p.c_s, p.c_s],
    ])
    # Generalised forces of the inputs: the tyre pushes the wheel by k_t x_r,
    # the damper force pulls the body down and pushes the wheel up.
    input_forces = np.array([[0.0, 0.0], [0.0, -1.0], [p.k_t, 1.0]])
    inv_mass = np.linalg.inv(mass)
    A = np.block([
        [np.zeros((3, 3)), np.eye(3)],
        [-inv_mass @ stiffness, -inv_mass @ damping],
    ])
    B = np.vstack([np.zeros((3, 2)), inv_mass @ input_forces])
    acc_C, acc_D = A[3:], B[3:]
    selector = np.eye(6)

    def row(vector):
        return np.asarray(vector, dtype=float)

    C = np.vstack([
        selector,                                   # x_p .. v_us
        acc_C,                                      # a_p, a_s, a_us
        row([0, 0, 0, 0, 1, -1]),                   # v_rel
        acc_C[1] - acc_C[2],                        # a_rel
        row([0, 1, -1, 0, 0, 0]),                   # suspension_travel
        row([1, -1, 0, 0, 0, 0]),                   # seat_travel
        row([0, 0, -p.k_t, 0, 0, 0]),               # tyre_force
    ])
    D = np.vstack([
        np.zeros((6, 2)),
        acc_D,
        np.zeros((1, 2)),
        acc_D[1] - acc_D[2],
        np.zeros((2, 2)),
        row([[p.k_t, 0.0]]),
    ])
    return control.ss(
        A, B, C, D, inputs=list(INPUT_NAMES), states=list(STATE_NAMES),
        outputs=list(OUTPUT_NAMES), name=name)


def check_signal_names(names, available, argument):
    """Check that every name is one of ``available``.

    Parameters
    ----------
    names : str or sequence of str
        Names to check.
    available : sequence of str
        Accepted names.
    argument : str
        Name of the argument being checked, used in the error message.

    Returns
    -------
    list of str
        ``names`` as a list.

    Raises
    ------
    ValueError
        If a name is not available; the message lists the accepted names.
    TypeError
        If a name is not a string.
    """
    if isinstance(names, str):
        names = [names]
    names = list(names)
    for item in names:
        if not isinstance(item, str):
            raise TypeError(f"{argument} must hold signal names (str), got {item!r}")
        if item not in available:
            raise ValueError(
                f"{argument}: unknown signal {item!r}; available signals are "
                f"{', '.join(available)}")
    return names

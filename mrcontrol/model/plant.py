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
from collections.abc import Mapping
from functools import partial

import control
import numpy as np
from array_api_compat import is_array_api_obj

from ..blocks.checks import block_name, choice, real_array
from ..blocks.declaration import ParameterKeys, make_block, namespace, stack_rows
from .params import GRAVITY, PARAM_RANGES, QuarterCarParams
from .signals import INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES

__all__ = [
    "TYRE_MODELS",
    "quarter_car",
    "plant_dynamics",
    "plant_outputs",
    "passive_statespace",
]

_FIELDS = tuple(f.name for f in dataclasses.fields(QuarterCarParams))

#: Tyre contact models of :func:`quarter_car`.
TYRE_MODELS = ("linear", "unilateral")

# Outputs that depend on the inputs at the same instant (direct feedthrough).
_FEEDTHROUGH = {"a_p": (), "a_s": ("x_r", "F_MR"), "a_us": ("x_r", "F_MR"),
                "a_rel": ("x_r", "F_MR"), "tyre_force": ("x_r",)}


def _foreign(value):
    """True for an array of another namespace than numpy (a JAX array or tracer)."""
    return is_array_api_obj(value) and not isinstance(value, (np.ndarray, np.generic))


def _state_like(value, name, rows, what):
    """``value`` checked to have shape ``(rows,)`` or ``(rows, N)`` (finite if numpy)."""
    if not _foreign(value):
        value = real_array(value, name)
    shape = tuple(value.shape)
    if len(shape) not in (1, 2) or shape[0] != rows:
        raise ValueError(f"{name} must have shape ({rows},) or ({rows}, N) ({what}), "
                         f"got shape {shape}")
    return value


def _checked(x, u, car, tyre):
    """The arguments of :func:`plant_dynamics` and :func:`plant_outputs`, checked.

    Returns ``(x, u, values, unilateral, numpy)``; ``numpy`` is false for JAX
    arrays or tracers, whose values cannot be checked (their shapes are).
    """
    unilateral = choice(tyre, "tyre", TYRE_MODELS) == "unilateral"
    x = _state_like(x, "x", len(STATE_NAMES), ", ".join(STATE_NAMES))
    u = _state_like(u, "u", len(INPUT_NAMES), ", ".join(INPUT_NAMES))
    if isinstance(car, QuarterCarParams):
        values = car.as_dict()
    else:
        if not isinstance(car, Mapping):
            raise TypeError("car must be a QuarterCarParams or a mapping of its fields "
                            f"({', '.join(_FIELDS)}), got {type(car).__name__}")
        unknown = sorted(map(repr, set(car) - set(_FIELDS)))
        missing = [f for f in _FIELDS if f not in car]
        if unknown or missing:
            raise ValueError(f"car must map every QuarterCarParams field "
                             f"({', '.join(_FIELDS)}) to a number or an array; unknown "
                             f"{', '.join(unknown) or 'none'}, missing "
                             f"{', '.join(missing) or 'none'}")
        values = {f: car[f] if _foreign(car[f]) else
                  real_array(car[f], f"car[{f!r}]", **PARAM_RANGES[f]) for f in _FIELDS}
    numpy = not any(map(_foreign, (x, u, *values.values())))
    try:
        np.broadcast_shapes(x.shape[1:], u.shape[1:], *(np.shape(v) for v in values.values()))
    except ValueError:
        raise ValueError(
            f"x, u and car must have batch shapes that broadcast, got x {tuple(x.shape)}, u "
            f"{tuple(u.shape)} and car {sorted({tuple(np.shape(v)) for v in values.values()})}"
        ) from None
    return x, u, values, unilateral, numpy


def _finite(out, function):
    """``out`` if every value is finite; else the arguments overflowed (numpy only)."""
    if not np.all(np.isfinite(out)):
        raise ValueError(f"{function}: x, u and car give non-finite values (an overflow); "
                         "they must be of the magnitude of a car's states, road and "
                         "parameters")
    return out


def _tyre_force(x_us, x_r, p, unilateral):
    """Dynamic tyre force ``k_t (x_r - x_us)``; a unilateral tyre cannot pull."""
    force = p["k_t"] * (x_r - x_us)
    if not unilateral:
        return force
    xp = namespace(force)
    static = (p["m_p"] + p["m_s"] + p["m_us"]) * GRAVITY
    return xp.maximum(force, -static)


def _accelerations(x, u, p, unilateral):
    x_p, x_s, x_us, v_p, v_s, v_us = (x[k] for k in range(6))
    x_r, f_mr = u[0], u[1]
    seat_force = p["k_p"] * (x_p - x_s) + p["c_p"] * (v_p - v_s)
    suspension_force = p["k_s"] * (x_s - x_us) + p["c_s"] * (v_s - v_us)
    tyre = _tyre_force(x_us, x_r, p, unilateral)
    a_p = -seat_force / p["m_p"]
    a_s = (seat_force - suspension_force - f_mr) / p["m_s"]
    a_us = (suspension_force + f_mr + tyre) / p["m_us"]
    return a_p, a_s, a_us, tyre


def plant_dynamics(x, u, car, *, tyre="linear"):
    """State derivative of the quarter car (paper eqs. 5-7).

    Written once for any array namespace (numpy, JAX) and broadcasting over
    a trailing batch axis.

    Parameters
    ----------
    x : array_like, shape (6,) or (6, N)
        States ``x_p, x_s, x_us, v_p, v_s, v_us`` (m, m/s).
    u : array_like, shape (2,) or (2, N)
        Inputs ``x_r`` (m) and ``F_MR`` (N). A 1-D input broadcasts over a
        batch of states.
    car : QuarterCarParams or mapping
        Plant parameters, or a mapping of every one of its field names to a
        number or an array of shape ``(N,)`` (one value per batch column).
    tyre : {"linear", "unilateral"}, optional
        Tyre contact model (see :func:`quarter_car`).

    Returns
    -------
    array, shape (6,) or (6, N)
        ``[v_p, v_s, v_us, a_p, a_s, a_us]``.

    Raises
    ------
    ValueError
        If ``x`` or ``u`` has another shape or a non-finite value, the batch
        shapes do not broadcast, ``car`` lacks a field or has an unknown
        one or a value out of its range, ``tyre`` is unknown, or the result
        overflows. JAX arrays are checked for their shapes only.
    TypeError
        If ``x``, ``u`` or a parameter is not real, or ``car`` is neither
        a QuarterCarParams nor a mapping.
    """
    return _checked_call(_dynamics, "plant_dynamics", x, u, car, tyre)


def _checked_call(function, label, x, u, car, tyre):
    """``function(x, u, p, unilateral)`` stacked, after the checks; finite on numpy."""
    x, u, p, unilateral, numpy = _checked(x, u, car, tyre)
    if not numpy:
        return stack_rows(function(x, u, p, unilateral))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return _finite(stack_rows(function(x, u, p, unilateral)), label)


def _dynamics(x, u, p, unilateral):
    """:func:`plant_dynamics` without checks, as rows (the block's update function)."""
    a_p, a_s, a_us, _ = _accelerations(x, u, p, unilateral)
    return x[3], x[4], x[5], a_p, a_s, a_us


def plant_outputs(x, u, car, *, tyre="linear"):
    """Named outputs of the quarter car, in the order of :data:`OUTPUT_NAMES`.

    Parameters
    ----------
    x : array_like, shape (6,) or (6, N)
        States ``x_p, x_s, x_us, v_p, v_s, v_us``.
    u : array_like, shape (2,) or (2, N)
        Inputs ``x_r`` and ``F_MR``.
    car : QuarterCarParams or mapping
        Plant parameters (see :func:`plant_dynamics`).
    tyre : {"linear", "unilateral"}, optional
        Tyre contact model (see :func:`quarter_car`).

    Returns
    -------
    array, shape (14,) or (14, N)
        Displacements, velocities and accelerations of seat, body and wheel,
        piston velocity and acceleration, suspension travel ``x_s - x_us``,
        seat travel ``x_p - x_s`` and dynamic tyre force
        ``k_t (x_r - x_us)`` (never below minus the static load with a
        unilateral tyre).

    Raises
    ------
    ValueError, TypeError
        As :func:`plant_dynamics`.
    """
    return _checked_call(_outputs, "plant_outputs", x, u, car, tyre)


def _outputs(x, u, p, unilateral):
    """:func:`plant_outputs` without checks, as rows (the block's output function)."""
    x_p, x_s, x_us, v_p, v_s, v_us = (x[k] for k in range(6))
    a_p, a_s, a_us, tyre_force = _accelerations(x, u, p, unilateral)
    return (x_p, x_s, x_us, v_p, v_s, v_us, a_p, a_s, a_us,
            v_s - v_us, a_s - a_us, x_s - x_us, x_p - x_s, tyre_force)


def _bound_call(function, bound, unilateral, t, x, u, params):
    return function(x, u, bound(params), unilateral)


def _renamed_car(car, tyre, name):
    return quarter_car(car, name, tyre=tyre)


def quarter_car(car=None, name="plant", *, tyre="linear"):
    """Quarter car with passenger seat as a :class:`control.NonlinearIOSystem`.

    Parameters
    ----------
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.
    name : str, optional
        System name, ``"plant"`` by default. It also prefixes the block's
        parameter names (``"plant_m_p"``, ...), so that ``interconnect``,
        which merges every block's ``params`` into one dictionary, never
        confuses them with another block's.
    tyre : {"linear", "unilateral"}, optional
        Tyre contact. ``"linear"`` (default, as in the paper, and what its
        Table 3 needs): a linear spring that can pull the wheel down, so
        the wheel never leaves the road in the model; a lift-off shows as a
        dynamic tyre force below minus the static load, which the metric
        ``"tyre_off_ground_time"`` counts and :func:`mrcontrol.compare`
        reports. ``"unilateral"``: the tyre cannot pull; the total tyre
        force ``static load + k_t (x_r - x_us)`` is held at zero while the
        wheel is airborne.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x_r`` (m) and ``F_MR`` (N); states ``x_p, x_s, x_us, v_p,
        v_s, v_us``; outputs :data:`OUTPUT_NAMES`. The parameters can be
        changed per simulation, e.g. ``params={"plant_c_s": 1500.0}``, or
        be arrays of one value per scenario in a batch.

    Raises
    ------
    ValueError, TypeError
        If a parameter is invalid, ``tyre`` is unknown or ``name`` is not a
        non-empty string.

    Examples
    --------
    >>> import mrcontrol
    >>> car = mrcontrol.quarter_car()
    >>> car.input_labels
    ['x_r', 'F_MR']
    >>> car.params['plant_k_t']
    180000.0
    """
    p = QuarterCarParams.coerce(car, "car")
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty string, got {name!r}")
    choice(tyre, "tyre", TYRE_MODELS)
    keys = ParameterKeys(name, p.as_dict())
    bound, unilateral = keys.values, tyre == "unilateral"
    # partial, not closures: a block pickles (a saved loop, dask)
    return make_block(
        partial(_bound_call, _dynamics, bound, unilateral),
        partial(_bound_call, _outputs, bound, unilateral), inputs=INPUT_NAMES,
        states=STATE_NAMES, outputs=OUTPUT_NAMES, name=name, params=keys,
        feedthrough=_FEEDTHROUGH, param_ranges=PARAM_RANGES,
        rebuild=partial(_renamed_car, p, tyre), key=("quarter_car", tyre),
        rows=True, derivative_outputs=("v_p", "v_s", "v_us", "a_p", "a_s", "a_us"))


def passive_statespace(car=None, name="plant"):
    """Linear state-space model of the quarter car, built analytically.

    With ``F_MR`` as an input the model is exact: the plant itself is
    linear, only the damper makes the closed loop nonlinear. Setting
    ``F_MR = 0`` gives the passive car (basal damping ``c_s`` only).

    Parameters
    ----------
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.
    name : str, optional
        System name.

    Returns
    -------
    control.StateSpace
        Same state, input and output names as :func:`quarter_car`.

    Raises
    ------
    ValueError, TypeError
        If a parameter is invalid or ``name`` is not a non-empty string
        without dots.

    Examples
    --------
    >>> import mrcontrol
    >>> sys = mrcontrol.passive_statespace()
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (6, 2, 14)
    """
    p = QuarterCarParams.coerce(car, "car")
    name = block_name(name)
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

"""Spencer's modified Bouc-Wen MR-damper model as a python-control block.

Spencer, B. F., Dyke, S. J., Sain, M. K. and Carlson, J. D. (1997),
"Phenomenological model for magnetorheological dampers", Journal of
Engineering Mechanics 123(3), 230-238. With ``x`` the piston displacement,
``y`` the internal displacement, ``z`` the evolutionary variable and ``u``
the filtered command voltage::

    F   = c1 y' + k1 (x - x0)
    y'  = (alpha z + c0 x' + k0 (x - y)) / (c0 + c1)
    z'  = -gamma |x' - y'| z |z|^(n-1) - beta (x' - y') |z|^n + A (x' - y')
    u'  = -eta (u - v)
    alpha = alpha_a + alpha_b u,  c1 = c1a + c1b u,  c0 = c0a + c0b u

``v`` is the command voltage, 0 to 2.25 V in Spencer's tests; ``u`` is the
first-order filter of the coil dynamics.

Inverse: at a known state and piston velocity the force depends on ``u``
alone, ``F(u) = (c1a + c1b u) (P + Q u) / (S + T u) + k1 (x - x0)`` with
``P = alpha_a z + c0a x' + k0 (x - y)``, ``Q = alpha_b z + c0b x'``,
``S = c0a + c1a``, ``T = c0b + c1b``: ``F(u) = F_desired`` is a quadratic in
``u`` (nearly affine: ``c1b`` is 1 % of ``c1a``).
:meth:`SpencerBoucWen.current_xp` solves it in [0, u_max], takes the nearest
achievable force where there is no solution, and returns the current whose
voltage the coil filter settles to. The coil filter itself (``eta``, about
30 Hz) delays the force after a change of the command; the inverse does not
anticipate it.
"""

from dataclasses import dataclass, fields

import numpy as np

from ..blocks.checks import positive, real
from ..blocks.declaration import namespace
from ._checks import not_nan
from .model import DamperModel

__all__ = [
    "SpencerParameters",
    "SPENCER_1997",
    "BOUC_WEN_SOLVER_SETTINGS",
    "SpencerBoucWen",
]


@dataclass(frozen=True)
class SpencerParameters:
    """Parameters of Spencer's modified Bouc-Wen model, SI units.

    Attributes
    ----------
    c0a, c0b : float
        Viscous damping at large velocity, ``c0 = c0a + c0b u``: N s/m and
        N s/(m V).
    k0 : float
        Stiffness at large velocity, N/m.
    c1a, c1b : float
        Dashpot producing the roll-off at low velocity: N s/m, N s/(m V).
    k1 : float
        Accumulator stiffness, N/m.
    x0 : float
        Initial displacement of the accumulator spring k1, m.
    alpha_a, alpha_b : float
        Evolutionary-variable gain, ``alpha = alpha_a + alpha_b u``: N/m and
        N/(m V).
    gamma, beta : float
        Bouc-Wen shape parameters, m^-2 (for n = 2).
    A : float
        Bouc-Wen parameter, dimensionless.
    n : float
        Bouc-Wen exponent.
    eta : float
        Bandwidth of the command filter, 1/s.
    u_max : float
        Largest command voltage of the tests, V.
    """

    c0a: float
    c0b: float
    k0: float
    c1a: float
    c1b: float
    k1: float
    x0: float
    alpha_a: float
    alpha_b: float
    gamma: float
    beta: float
    A: float
    n: float
    eta: float
    u_max: float = 2.25

    def __post_init__(self):
        # Types and finiteness here; :class:`SpencerBoucWen` checks the signs.
        for f in fields(self):
            object.__setattr__(self, f.name, real(getattr(self, f.name), f.name))


#: Spencer et al. (1997) set converted to SI (source values in N, cm, V):
#: c0a 21.0 N s/cm, c0b 3.50 N s/(cm V), k0 46.9 N/cm, c1a 283 N s/cm,
#: c1b 2.95 N s/(cm V), k1 5.00 N/cm, x0 14.3 cm, alpha_a 140 N/cm,
#: alpha_b 695 N/(cm V), gamma = beta = 363 cm^-2, A = 301, n = 2,
#: eta = 190 1/s. Factor 100 per cm (1e4 per cm^-2).
SPENCER_1997 = SpencerParameters(
    c0a=21.0e2, c0b=3.50e2, k0=46.9e2, c1a=283e2, c1b=2.95e2, k1=5.00e2, x0=14.3e-2,
    alpha_a=140e2, alpha_b=695e2, gamma=363e4, beta=363e4, A=301.0, n=2.0, eta=190.0,
    u_max=2.25)

#: Solver settings of the python-control engine for closed loops containing the
#: Bouc-Wen block, to pass as ``**BOUC_WEN_SOLVER_SETTINGS`` to
#: :func:`mrcontrol.simulate` (the adaptive reference; the default engines need
#: none, see :class:`SpencerBoucWen`).
#: The ``z`` equation has a local rate of about :math:`2 \gamma |\dot x| |z|`
#: (7e3 1/s at 0.16 m/s, 5e4 1/s at 1 m/s): stiff at the piston speeds of a step, so an
#: implicit-switching solver (LSODA) is used. atol 1e-9 is far below the
#: smallest state scale (z ~ 6e-3 m, y ~ 1e-3 m).
BOUC_WEN_SOLVER_SETTINGS = {
    "engine": "python-control",
    "solve_ivp_method": "LSODA",
    "solve_ivp_kwargs": {"rtol": 1e-6, "atol": 1e-9},
}


class SpencerBoucWen(DamperModel):
    """Spencer's modified Bouc-Wen MR damper driven through a current.

    Parameters
    ----------
    parameters : SpencerParameters, optional
        Default :data:`SPENCER_1997`.
    i_max : float, optional
        Current (A) that maps to the largest command voltage ``u_max``;
        default 2.0.

    Notes
    -----
    The published model is voltage driven. To swap with the Choi block, the
    block input keeps the name ``i`` (A) and is mapped linearly to the
    command voltage, ``v = i u_max / i_max`` (2 A -> 2.25 V by default), after
    saturation to [0, i_max]. This is a scaling, not a property of the
    Spencer damper (a 3 kN laboratory damper, smaller than the paper's).

    States (in order): ``x`` piston displacement (m, from the start of the
    simulation), ``y`` internal displacement (m), ``z`` evolutionary
    variable (m), ``u`` filtered command voltage (V). At rest the force is
    the accumulator preload ``-k1 x0`` (-71.5 N for :data:`SPENCER_1997`).

    Stiffness: the Jacobian of the state derivative has one fast eigenvalue,
    carried by ``z``, about ``-(gamma + beta) |x' - y'| |z|`` near saturation
    (-8e3 1/s at 0.1 m/s, -9e4 1/s at 1 m/s for :data:`SPENCER_1997`), and
    ``-A alpha / (c0 + c1)`` near ``z = 0`` (-140 to -1600 1/s); ``y`` is slow
    (its own rate ``k0 / (c0 + c1)`` is 0.15 1/s: a large ``c1`` slows it),
    and ``u`` has the coil filter's 190 1/s. An explicit RK4 step must stay
    below about 3e-5 s; the model declares ``z`` stiff (``stiff_states``), so
    the fixed-step engines integrate a loop with it by the linearly implicit
    ROS3 scheme at ``max_step`` (:mod:`mrcontrol.engine.solvers`), without a
    step to choose.

    As a :class:`~mrcontrol.damper.DamperModel`: the force reads the current
    only through the filtered voltage ``u`` (``force_reads_current`` is
    False); :meth:`current_xp` is the inverse (see the module notes), and
    the validated :meth:`state_current` its checked form.

    Examples
    --------
    >>> import numpy as np
    >>> from mrcontrol.damper import SpencerBoucWen
    >>> m = SpencerBoucWen()
    >>> state = np.array([0.002, 0.001, 0.004, 0.0])
    >>> i = m.state_current(800.0, 0.1, state)
    >>> u = float(m.command_voltage(i))            # the voltage the coil settles to
    >>> round(float(m.force([*state[:3], u], 0.1)), 6)
    800.0
    """

    state_names = ("x", "y", "z", "u")
    force_reads_current = False
    state_reads_current = True
    #: The stiff state: the evolutionary variable ``z`` (see the class notes).
    stiff_states = ("z",)
    #: Step (s) of the engines' linearly implicit scheme that resolves ``z``'s
    #: switching at a velocity reversal (0.1 % on the paper's metrics).
    max_step = 5e-4

    def __init__(self, parameters=SPENCER_1997, i_max=2.0):
        if not isinstance(parameters, SpencerParameters):
            raise TypeError("parameters must be a SpencerParameters, got "
                            f"{type(parameters).__name__}")
        for f in fields(parameters):
            value = getattr(parameters, f.name)
            if not np.isfinite(value) or (value < 0 and f.name != "x0"):
                raise ValueError(f"parameter {f.name} must be finite and >= 0, got {value!r}")
        self.parameters = parameters
        self.i_max = positive(i_max, "i_max")

    def __repr__(self):
        return f"SpencerBoucWen(i_max={self.i_max!r})"

    @property
    def cache_key(self):
        """Parameters and current scale (see :class:`DamperModel`)."""
        return ("bouc_wen", self.parameters, self.i_max)

    def command_voltage(self, current):
        """Command voltage in V for a current in A (saturated to [0, i_max])."""
        i = np.clip(np.asarray(current, dtype=float), 0.0, self.i_max)
        return i * (self.parameters.u_max / self.i_max)

    def _internal_velocity(self, state, velocity):
        p = self.parameters
        x, y, z, u = state
        c0 = p.c0a + p.c0b * u
        c1 = p.c1a + p.c1b * u
        alpha = p.alpha_a + p.alpha_b * u
        return (alpha * z + c0 * velocity + p.k0 * (x - y)) / (c0 + c1), c1

    def derivatives(self, state, velocity, current):
        """State derivative for a piston velocity (m/s) and current (A).

        Parameters
        ----------
        state : array_like
            ``(4,)`` or ``(4, N)``: x, y, z, u.
        velocity, current : float or array_like
            Scalars or ``(N,)``.

        Returns
        -------
        ndarray
            Same shape as ``state``.
        """
        return self._derivatives(np.asarray(state, dtype=float), velocity, current)

    def _derivatives(self, state, velocity, current):
        """:meth:`derivatives` without conversion, for any array namespace."""
        p = self.parameters
        xp = namespace(state, velocity, current)
        ydot, _ = self._internal_velocity(state, velocity)
        z, u = state[2], state[3]
        slip = velocity - ydot
        abs_z_n1 = _power(xp, xp.abs(z), p.n - 1.0)
        zdot = (-p.gamma * xp.abs(slip) * z * abs_z_n1
                - p.beta * slip * abs_z_n1 * xp.abs(z) + p.A * slip)
        voltage = xp.clip(current, 0.0, self.i_max) * (p.u_max / self.i_max)
        udot = -p.eta * (u - voltage)
        return xp.stack(xp.broadcast_arrays(0.0 * ydot + velocity, ydot, zdot, udot))

    def force(self, state, velocity):
        """Damper force in N (positive resisting extension).

        Parameters
        ----------
        state : array_like
            ``(4,)`` or ``(4, N)``.
        velocity : float or array_like
            Piston velocity in m/s.

        Returns
        -------
        ndarray
        """
        return self._force(not_nan(state, "state"), not_nan(velocity, "velocity"))

    def _force(self, state, velocity):
        """:meth:`force` without validation, for any array namespace."""
        ydot, c1 = self._internal_velocity(state, velocity)
        return c1 * ydot + self.parameters.k1 * (state[0] - self.parameters.x0)

    # -- the damper-model protocol (array level, any namespace) -----------
    def derivative_xp(self, state, velocity, current):
        """State derivative (array level; see :meth:`derivatives`)."""
        return self._derivatives(state, velocity, current)

    def force_xp(self, state, velocity, current):
        """Force from the state (array level; the current acts through ``u``)."""
        return self._force(state, velocity)

    def current_xp(self, force, velocity, state):
        """Current whose filtered voltage gives ``force`` (array level).

        Solves ``F(u) = force`` (the module notes) for the filtered voltage
        ``u`` in [0, u_max] at the state's ``x, y, z``; where no voltage
        gives the force, the one giving the nearest achievable force (an end
        of the range, or an extremum of ``F`` inside it). Returns the current
        ``u i_max / u_max``.
        """
        p = self.parameters
        if p.u_max <= 0:
            return 0.0 * (force + velocity + state[0])
        xp = namespace(force, velocity, state)
        x, y, z = state[0], state[1], state[2]
        n0, n1, n2, s, t = _force_polynomial(p, x, y, z, velocity)
        g = force - p.k1 * (x - p.x0)
        # F(u) = force:  n2 u^2 + (n1 - g t) u + (n0 - g s) = 0.
        zero = 0.0 * g
        u = xp.clip(xp.stack([
            zero, zero + p.u_max,
            *_quadratic_roots(xp, n2 + zero, n1 - g * t, n0 - g * s),
            # the extrema of F(u): n2 t u^2 + 2 n2 s u + (n1 s - n0 t) = 0
            *_quadratic_roots(xp, n2 * t + zero, 2.0 * n2 * s + zero, n1 * s - n0 * t + zero)]),
            0.0, p.u_max)
        den = s + u * t
        f = xp.where(den > 0, (n0 + u * (n1 + u * n2)) / xp.where(den > 0, den, 1.0), 0.0)
        # The candidate nearest the request; the first of equals (0 V before the rest).
        index = xp.argmin(xp.abs(f - g), axis=0)
        best = xp.take_along_axis(u, xp.expand_dims(index, axis=0), axis=0)[0]
        return best * (self.i_max / p.u_max) + 0.0      # + 0.0: no -0.0


def _power(xp, a, exponent):
    """``a ** exponent`` for ``a >= 0``, with finite derivatives of every order at 0.

    Integer exponents are products (``|z|`` for the published ``n = 2``);
    others are 0 at ``a = 0`` with zero derivatives there, not ``0 * inf``:
    the engines' stiff scheme differentiates the state derivative, and a
    gradient through it differentiates it again.
    """
    if exponent == 0:
        return 1.0 + 0.0 * a
    if float(exponent).is_integer() and 0 < exponent <= 4:
        out = a
        for _ in range(int(exponent) - 1):
            out = out * a
        return out
    positive = a > 0
    return xp.where(positive, xp.where(positive, a, 1.0) ** exponent, 0.0)


def _force_polynomial(p, x, y, z, velocity):
    """``F - k1 (x - x0) = (n0 + n1 u + n2 u^2) / (s + t u)`` at a state and velocity."""
    big_p = p.alpha_a * z + p.c0a * velocity + p.k0 * (x - y)
    big_q = p.alpha_b * z + p.c0b * velocity
    n0 = p.c1a * big_p
    n1 = p.c1a * big_q + p.c1b * big_p
    n2 = p.c1b * big_q
    return n0, n1, n2, p.c0a + p.c1a, p.c0b + p.c1b


def _quadratic_roots(xp, a, b, c):
    """Both real roots of ``a u^2 + b u + c = 0`` (0 where there is none), any namespace.

    The stable form ``q = -(b + sign(b) sqrt(b^2 - 4 a c)) / 2``, roots ``q / a``
    and ``c / q``, also gives the root of the linear case ``a = 0``; no
    division by zero (a candidate 0 is harmless: 0 is a candidate anyway).
    """
    disc = b * b - 4.0 * a * c
    real_roots = disc >= 0
    # (a square root of 0 has an infinite derivative: take it of 1 there, a NaN-free gradient)
    positive = disc > 0
    root = xp.where(positive, xp.sqrt(xp.where(positive, disc, 1.0)), 0.0)
    q = -0.5 * (b + xp.where(b >= 0, root, -root))
    q_ok = real_roots & (q != 0)
    a_ok = q_ok & (a != 0)
    first = xp.where(a_ok, q / xp.where(a_ok, a, 1.0), 0.0)
    second = xp.where(q_ok, c / xp.where(q_ok, q, 1.0), 0.0)
    return first, second

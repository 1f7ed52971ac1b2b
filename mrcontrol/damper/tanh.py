"""The hyperbolic-tangent MR-damper model (Kwok et al. 2006) and its inverse.

Kwok, N. M., Ha, Q. P., Nguyen, T. H., Li, J. and Samali, B. (2006), "A novel
hysteretic model for magnetorheological fluid dampers and parameter
identification using particle swarm optimization", Sensors and Actuators A
132, 441-451. With ``x`` the piston displacement and ``i`` the coil current::

    F = c(i) x' + k x + alpha(i) tanh(beta x' + delta sign(x)) + f0
    c(i) = c0 + c1 i,   alpha(i) = alpha0 + alpha1 i

The ``tanh`` term is the yield force; ``delta sign(x)`` shifts it between the
accelerating and decelerating halves of a stroke and so opens the
force-velocity loop (the pre-yield hysteresis). The model has one state, the
piston displacement ``x`` (m, from the start of the simulation).

Inverse: at a state and velocity the force is affine in the current,
``F = B + i C`` with ``B = c0 x' + k x + alpha0 T + f0``,
``C = c1 x' + alpha1 T`` and ``T = tanh(beta x' + delta sign(x))``, so
:meth:`TanhDamper.current_xp` is ``(F - B) / C`` clipped to [0, i_max] (the
nearest achievable force, since the force is monotone in the current).
"""

from dataclasses import dataclass, fields

from ..blocks.checks import positive, real
from ..blocks.declaration import namespace
from .model import DamperModel

__all__ = ["TanhParameters", "TANH_SPENCER_FIT", "TanhDamper"]


@dataclass(frozen=True)
class TanhParameters:
    """Parameters of the hyperbolic-tangent damper model, SI units.

    Attributes
    ----------
    c0, c1 : float
        Viscous damping, ``c = c0 + c1 i``: N s/m and N s/(m A).
    k : float
        Stiffness, N/m.
    alpha0, alpha1 : float
        Yield force, ``alpha = alpha0 + alpha1 i``: N and N/A.
    beta : float
        Velocity scale of the yield, s/m (``1 / beta`` is the velocity over
        which the force rises to the yield force).
    delta : float
        Hysteresis shift of the ``tanh`` argument, dimensionless.
    f0 : float
        Force offset (accumulator preload), N.
    """

    c0: float
    c1: float
    k: float
    alpha0: float
    alpha1: float
    beta: float
    delta: float
    f0: float

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, real(getattr(self, f.name), f.name))


#: A tanh model fitted to the virtual test rig of :data:`~mrcontrol.damper.SPENCER_1997`
#: (``SpencerBoucWen()``, 0-2 A, 5-15 mm, 1-3 Hz, rounded; see :doc:`/damper`): a
#: damper of the same size. The fit finds no ``delta`` shift worth keeping.
TANH_SPENCER_FIT = TanhParameters(c0=1.5e3, c1=850.0, k=4.5e3, alpha0=130.0, alpha1=400.0,
                                  beta=44.0, delta=0.0, f0=-70.0)


class TanhDamper(DamperModel):
    """Hyperbolic-tangent MR damper (Kwok et al. 2006) with its inverse.

    Parameters
    ----------
    parameters : TanhParameters, optional
        Default :data:`TANH_SPENCER_FIT`.
    i_max : float, optional
        Largest coil current in A, default 2.0.

    Notes
    -----
    State (``state_names``): ``x``, the piston displacement in m from the
    start of the simulation (``x' = v``). The force reads the current at the
    same instant; the state does not. ``sign(0) = 0``: at rest the ``delta``
    shift is off.

    Examples
    --------
    >>> from mrcontrol.damper import TanhDamper
    >>> d = TanhDamper()
    >>> i = d.state_current(800.0, 0.1, [0.002])
    >>> round(float(d.state_force([0.002], 0.1, i)), 6)
    800.0
    """

    state_names = ("x",)
    force_reads_current = True
    state_reads_current = False

    def __init__(self, parameters=TANH_SPENCER_FIT, i_max=2.0):
        if not isinstance(parameters, TanhParameters):
            raise TypeError("parameters must be a TanhParameters, got "
                            f"{type(parameters).__name__}")
        for name in ("c0", "c1", "alpha0", "alpha1", "beta"):
            real(getattr(parameters, name), f"parameter {name}", low=0.0)
        self.parameters = parameters
        self.i_max = positive(i_max, "i_max")

    def __repr__(self):
        return f"TanhDamper({self.parameters!r}, i_max={self.i_max!r})"

    @property
    def cache_key(self):
        """Parameters and current range (see :class:`DamperModel`)."""
        return ("tanh", self.parameters, self.i_max)

    def _affine(self, state, velocity):
        """``B, C`` of ``F = B + i C`` at a state and velocity (any namespace)."""
        p = self.parameters
        xp = namespace(state, velocity)
        x = state[0]
        t = xp.tanh(p.beta * velocity + p.delta * xp.sign(x))
        return p.c0 * velocity + p.k * x + p.alpha0 * t + p.f0, p.c1 * velocity + p.alpha1 * t

    # -- the damper-model protocol (array level, any namespace) -----------
    def derivative_xp(self, state, velocity, current):
        """``x' = v`` (array level)."""
        xp = namespace(state, velocity, current)
        return xp.stack([0.0 * state[0] + velocity + 0.0 * current])

    def force_xp(self, state, velocity, current):
        """Force in N (array level, no validation)."""
        b, c = self._affine(state, velocity)
        return b + current * c

    def current_xp(self, force, velocity, state):
        """Current in [0, i_max] for a desired force (array level).

        ``(F - B) / C`` clipped to [0, i_max]; where ``|C| < 1e-9 N/A`` the
        current does not change the force and 0 A is returned.
        """
        b, c = self._affine(state, velocity)
        xp = namespace(force, b, c)
        tiny = xp.abs(c) < 1e-9
        raw = xp.where(tiny, 0.0, (force - b) / xp.where(tiny, 1.0, c))
        return xp.clip(raw, 0.0, self.i_max) + 0.0

"""Branch selection of a two-branch damper model without an algebraic loop.

The Choi model uses the lower curve of its loop for positive piston
acceleration and the upper curve for negative acceleration. The piston
acceleration ``a_rel = x_s'' - x_us''`` depends on the damper force itself
(the plant output ``a_rel`` has direct feedthrough from ``F_MR``), so a
damper block that reads it closes an algebraic loop. Instead, the damper
estimates the acceleration from the piston velocity with a first-order
filter state ``z`` of its own::

    z' = (v_rel - z) / tau,      a_hat = (v_rel - z) / tau

``a_hat`` is the band-limited derivative ``s / (1 + tau s)`` of ``v_rel``;
it needs only ``v_rel``, which the plant outputs without feedthrough. The two
curves are blended with the smooth weight of the upper curve::

    w = 0.5 (1 - tanh(a_hat / a_eps))

Trade-off: the estimate lags the true acceleration by about ``tau`` (a phase
lag ``omega tau``: 0.03 rad at 5 Hz, 0.08 rad at 12.4 Hz for the default
1 ms), so branch switches come ``~tau`` late; a smaller ``tau`` is more exact
but makes the filter stiffer (eigenvalue ``-1/tau``), so an explicit solver
needs steps below about ``2.5 tau``. Near a switch, the branch change itself
feeds back through the plant and snaps the weight to the branch that is
consistent with the resulting acceleration, in a fraction of ``tau``; the
solver has to resolve that, which costs a few extra steps per switch. The
results converge as ``tau`` (and ``a_eps``) are refined; the tests measure
it.

:class:`BranchedDamper` joins a two-branch model and its branch mechanism
into one :class:`~mrcontrol.damper.DamperModel` with the state ``z``; the
damper and inverse blocks of a Choi model are built from it.
"""

from ..blocks.checks import positive
from ..blocks.declaration import namespace
from .model import DamperModel

__all__ = ["AccelerationBranch", "BranchedDamper"]


class AccelerationBranch:
    """Filtered-acceleration branch weight shared by damper and inverse blocks.

    Parameters
    ----------
    tau : float, optional
        Time constant of the derivative filter in s, > 0; default 1 ms.
    a_eps : float, optional
        Acceleration scale of the tanh blend in m/s^2, > 0; default
        0.1 m/s^2 (a switch from one curve to the other within
        ``|a_hat| < 2 a_eps``, 96 % of the way).

    Notes
    -----
    One state, ``z`` (m/s), the filtered piston velocity. Start it at the
    initial piston velocity (``0`` from rest) so the estimate starts at zero.

    Examples
    --------
    >>> from mrcontrol.damper import AccelerationBranch
    >>> b = AccelerationBranch(tau=1e-3, a_eps=0.1)
    >>> float(b.acceleration(0.0, 0.001))  # (v - z) / tau
    1.0
    >>> float(b.upper_weight(0.0, 0.0))
    0.5
    """

    #: Name of that state (the block name is prefixed by ``interconnect``).
    state_names = ("z",)

    def __init__(self, tau=1e-3, a_eps=0.1):
        self.tau = positive(tau, "tau")
        self.a_eps = positive(a_eps, "a_eps")

    def __repr__(self):
        return f"AccelerationBranch(tau={self.tau!r}, a_eps={self.a_eps!r})"

    def acceleration(self, z, velocity):
        """Estimated piston acceleration in m/s^2, ``(v - z) / tau``."""
        return (velocity - z) / self.tau

    def derivative(self, z, velocity):
        """State derivative ``z'`` (the same expression as the estimate)."""
        return self.acceleration(z, velocity)

    def upper_weight(self, z, velocity):
        """Weight in [0, 1] of the upper (negative-acceleration) curve.

        ``0.5 (1 - tanh(a_hat / a_eps))``, computed as the logistic function
        ``1 / (1 + exp(2 a_hat / a_eps))``: the same value (to rounding), and an
        exponential costs about a third of a ``tanh`` on large batches
        (``benchmarks/numpy_costs.py``). The exponent is capped at 80, where the
        weight is below 2e-35, so that it never overflows.
        """
        xp = namespace(z, velocity)
        exponent = xp.minimum((velocity - z) * (2.0 / (self.tau * self.a_eps)), 80.0)
        return 1.0 / (1.0 + xp.exp(exponent))


class BranchedDamper(DamperModel):
    """A two-branch damper model with its branch mechanism, as a :class:`DamperModel`.

    The model's state is the filter state ``z`` of the branch mechanism; its
    force is the two curves blended with the branch weight,
    ``F = model.branch_force_xp(v, i, branch.upper_weight(z, v))``, and its
    inverse (where the model offers ``branch_current_xp``) the current for a
    force on that blend. :meth:`ChoiPolynomialDamper.with_branch
    <mrcontrol.damper.ChoiPolynomialDamper.with_branch>` returns one.

    Parameters
    ----------
    model : ChoiPolynomialDamper or two-branch model
        An object with ``i_max``, ``branch_force_xp(velocity, current,
        weight)`` (the force at an upper-curve weight in [0, 1], any array
        namespace) and optionally ``branch_current_xp(force, velocity,
        weight)`` (its inverse, within [0, i_max]). A ``BranchedDamper``
        gives its own two-branch model.
    branch : AccelerationBranch, optional
        Default ``AccelerationBranch()`` (tau = 1 ms, a_eps = 0.1 m/s^2).

    Examples
    --------
    >>> from mrcontrol.damper import AccelerationBranch, BranchedDamper, ChoiPolynomialDamper
    >>> choi = ChoiPolynomialDamper()
    >>> d = BranchedDamper(choi, AccelerationBranch(a_eps=1.0))
    >>> d.state_names
    ('z',)
    >>> # z = v: no estimated acceleration, the mean of the two curves
    >>> f = d.state_force([0.1], 0.1, 1.0)
    >>> bool(abs(f - choi.force(0.1, 1.0, 0.5)) < 1e-9)
    True
    """

    force_reads_current = True
    state_reads_current = False

    def __init__(self, model, branch=None):
        if isinstance(model, BranchedDamper):
            model = model.model
        if not callable(getattr(model, "branch_force_xp", None)):
            raise TypeError("model must be a two-branch damper model (a ChoiPolynomialDamper "
                            "or an object with branch_force_xp), got "
                            f"{type(model).__name__}")
        if branch is None:
            branch = AccelerationBranch()
        if not isinstance(branch, AccelerationBranch):
            raise TypeError(f"branch must be an AccelerationBranch, got {type(branch).__name__}")
        positive(getattr(model, "i_max", None), "model.i_max")
        self.model = model
        self.branch = branch
        self.state_names = branch.state_names

    def __repr__(self):
        return f"BranchedDamper({self.model!r}, {self.branch!r})"

    def with_branch(self, branch=None):
        """The same two-branch model with another branch mechanism.

        Parameters
        ----------
        branch : AccelerationBranch, optional
            The new mechanism; ``None`` (default) keeps this one.

        Returns
        -------
        BranchedDamper
        """
        return self if branch is None else BranchedDamper(self.model, branch)

    @property
    def i_max(self):
        """Largest current in A, the two-branch model's."""
        return self.model.i_max

    @property
    def max_step(self):
        """Largest fixed step (s): the branch filter's ``tau`` (RK4 is stable to 2.8 tau)."""
        return self.branch.tau

    @property
    def has_inverse(self):
        """True if the two-branch model offers ``branch_current_xp``."""
        return callable(getattr(self.model, "branch_current_xp", None))

    @property
    def cache_key(self):
        """The two-branch model's key and the branch constants (``None`` without a key)."""
        inner = getattr(self.model, "cache_key", None)
        return None if inner is None else (inner, "branch", self.branch.tau, self.branch.a_eps)

    def derivative_xp(self, state, velocity, current):
        """Branch filter ``z' = (v - z) / tau`` (array level)."""
        xp = namespace(state, velocity)
        return xp.asarray(self.branch.derivative(state[0], velocity))[None, ...]

    def force_xp(self, state, velocity, current):
        """The two curves blended by the branch weight (array level)."""
        weight = self.branch.upper_weight(state[0], velocity)
        return self.model.branch_force_xp(velocity, current, weight)

    def current_xp(self, force, velocity, state):
        """Current for a force on the blended curve (array level)."""
        weight = self.branch.upper_weight(state[0], velocity)
        return self.model.branch_current_xp(force, velocity, weight)

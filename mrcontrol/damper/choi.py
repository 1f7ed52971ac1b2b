"""Choi polynomial MR-damper model (paper eqs. 1-4) and its inverse.

The damper force on each branch of the hysteresis loop is a 6th-order
polynomial in the piston velocity whose coefficients are affine in the coil
current (paper eqs. 1-3; the coefficient sets and the evidence for the
corrected one are in :mod:`mrcontrol.damper.coefficients`)::

    F = sum_k (b_k + c_k I) v^k,   v in mm/s (inside the fit only)

The public interface is SI (m/s, N, A); the mm/s of the fit stays in the
private helpers ``_poly_mm`` and ``_to_mm``.
"""

import numpy as np

from ..blocks.checks import at_most, choice, positive, real, real_array
from ..blocks.declaration import namespace, stack_rows
from ..model.params import QuarterCarParams
from .branch import AccelerationBranch, BranchedDamper
from .coefficients import (  # noqa: F401  (_poly_mm, _to_mm: private helpers tested here)
    DEFAULT_COEFFICIENT_SET,
    FIT_VELOCITY,
    MAX_FIT_VELOCITY,
    _check_velocity,
    _coefficient_set,
    _finite_result,
    _poly_mm,
    _to_mm,
    choi_coefficients,
)
from .model import DamperModel

__all__ = ["EXTRAPOLATION_POLICIES", "ChoiPolynomialDamper", "loop_branch"]

#: Policies accepted by ``ChoiPolynomialDamper(extrapolation=...)``.
EXTRAPOLATION_POLICIES = ("viscous", "hold", "polynomial")

_BRANCHES = {"lower": 0.0, "positive": 0.0, "upper": 1.0, "negative": 1.0}


class ChoiPolynomialDamper(DamperModel):
    """Choi polynomial MR damper with inverse and an out-of-range policy.

    Parameters
    ----------
    coefficients : str or ChoiCoefficients, optional
        ``"corrected"`` (default) or ``"printed"``. The default is the
        corrected set because with the printed ``b_4 = -1.63e-06`` of the
        negative-acceleration branch the two branches miss each other by
        about 2 kN at +/-157 mm/s at every current (the loop does not close),
        while with ``+1.63e-06`` they meet within 42 N at 0-2 A and the sign
        pattern of ``b_4`` then matches its partner's, as point symmetry of a
        damper loop demands. Re-run the evidence with
        :func:`loop_closure_gap` and :func:`point_symmetry_residual`.
    i_max : float, optional
        Largest coil current in A, default 2.0.
    v_fit : float, optional
        Half-width (m/s) of the velocity range in which the polynomial is
        used, default :data:`FIT_VELOCITY` (157 mm/s); in (0, 100].
    extrapolation : {"viscous", "hold", "polynomial"}, optional
        Policy for ``|v| > v_fit``. ``"viscous"`` (default): hold the force at
        the boundary and continue with the viscous slope ``beyond_slope``,
        i.e. a post-yield Bingham behaviour, ``F(v) = F(+/-v_fit) +
        c (v -/+ v_fit)``. ``"hold"``: the same with zero slope (force
        saturates). ``"polynomial"``: the raw polynomial, which diverges
        (tens of kN at 0.3 m/s); only to reproduce naive use of the paper.
    beyond_slope : float, optional
        Viscous slope ``c`` in N s/m for ``"viscous"``, >= 0. Default: the
        zero-current secant slope of the fitted loop,
        ``(F(v_fit, 0) - F(-v_fit, 0)) / (2 v_fit)`` averaged over both
        branches (about 1.59 kN s/m for the corrected set), i.e. the
        field-independent viscous part of the damper. It does not depend on
        the current, so the force beyond the range stays monotone in velocity
        for every current.

    Notes
    -----
    ``branch`` arguments accept ``"lower"`` (= ``"positive"``, positive
    piston acceleration), ``"upper"`` (= ``"negative"``) or a weight in
    [0, 1] of the upper curve, ``F = (1 - w) F_lower + w F_upper``; the
    weight form is what the blocks use. At fixed velocity and branch the
    force is affine in the current, ``F = B(v) + I C(v)``; the inverse uses
    that.

    As a :class:`~mrcontrol.damper.DamperModel` the model has one state,
    ``z``, the filter of its branch mechanism: ``with_branch(branch)`` gives
    the model with a chosen :class:`~mrcontrol.damper.AccelerationBranch`
    (a :class:`~mrcontrol.damper.BranchedDamper`); the protocol functions of
    the model itself use the default ``AccelerationBranch()``. The two-branch
    functions ``branch_force_xp(velocity, current, weight)`` and
    ``branch_current_xp(force, velocity, weight)`` are the array-level
    :meth:`force` and :meth:`current_for_force` at an upper-curve weight.

    Examples
    --------
    >>> from mrcontrol.damper import ChoiPolynomialDamper
    >>> d = ChoiPolynomialDamper()
    >>> f = d.force(0.1, 1.0, "upper")
    >>> round(float(d.current_for_force(f, 0.1, "upper")), 9)
    1.0
    """

    def __init__(self, coefficients=DEFAULT_COEFFICIENT_SET, i_max=2.0, v_fit=FIT_VELOCITY,
                 extrapolation="viscous", beyond_slope=None):
        self.coefficients = _coefficient_set(coefficients, "coefficients")
        self.i_max = positive(i_max, "i_max")
        self.v_fit = at_most(positive(v_fit, "v_fit"), MAX_FIT_VELOCITY, "v_fit")
        self.extrapolation = choice(extrapolation, "extrapolation", EXTRAPOLATION_POLICIES)
        if extrapolation == "viscous":
            if beyond_slope is None:
                beyond_slope = self._zero_current_secant()
            beyond_slope = real(beyond_slope, "beyond_slope", low=0.0)
        else:
            if beyond_slope not in (None, 0, 0.0):
                raise ValueError(
                    "beyond_slope applies only to extrapolation='viscous', "
                    f"got beyond_slope={beyond_slope!r} with {extrapolation!r}")
            beyond_slope = 0.0
        self.beyond_slope = beyond_slope

    def __repr__(self):
        return (f"ChoiPolynomialDamper(coefficients={self.coefficients.name!r}, "
                f"i_max={self.i_max!r}, v_fit={self.v_fit!r}, "
                f"extrapolation={self.extrapolation!r}, beyond_slope={self.beyond_slope!r})")

    @property
    def _coefficient_matrix(self):
        c = self.coefficients
        return np.array([c.b_lower, c.b_upper, c.c_lower, c.c_upper], dtype=float)

    @property
    def _blend_matrix(self):
        """Rows ``B_lower, B_upper - B_lower, C_lower, C_upper - C_lower`` (cached).

        A blend at weight ``w`` is then ``lower + w * difference``: two
        operations per coefficient instead of three.
        """
        key = self.coefficients
        cached = getattr(self, "_blend_cache", None)
        if cached is None or cached[0] is not key:
            lb, ub, lc, uc = self._coefficient_matrix
            cached = self._blend_cache = (key, np.array([lb, ub - lb, lc, uc - lc]))
        return cached[1]

    def _zero_current_secant(self):
        c = self.coefficients
        hi, lo = _to_mm(self.v_fit), _to_mm(-self.v_fit)
        rise = (_poly_mm(c.b_lower, hi) + _poly_mm(c.b_upper, hi)
                - _poly_mm(c.b_lower, lo) - _poly_mm(c.b_upper, lo))
        return float(rise / 2.0 / (2.0 * self.v_fit))

    # -- core, no validation (used by the blocks; any array namespace) -----
    def _affine(self, velocity, weight):
        """B(v), C(v) of ``F = B + I C`` for an upper-branch weight (SI)."""
        xp = namespace(velocity, weight)
        v = xp.asarray(velocity)
        if self.extrapolation == "polynomial":
            v_in = v
        else:
            v_in = xp.clip(v, -self.v_fit, self.v_fit)
        v_mm = _to_mm(v_in)
        # The four polynomials at once: one (4, 7) @ (7, ...) product with the
        # powers of v (a few array operations instead of 56 on large batches).
        powers = [xp.ones_like(v_mm), v_mm]
        for _ in range(5):
            powers.append(powers[-1] * v_mm)
        lower_b, rise_b, lower_c, rise_c = _tensordot(xp, self._blend_matrix, stack_rows(powers))
        b = lower_b + weight * rise_b
        k = lower_c + weight * rise_c
        if self.beyond_slope:
            b = b + self.beyond_slope * (v - v_in)
        return b, k

    def _force(self, velocity, current, weight):
        b, k = self._affine(velocity, weight)
        return b + current * k

    def _nearest_current(self, force, velocity, weight, i_max):
        """``(current in [0, i_max], force as an array, B, C)`` (no validation)."""
        b, k = self._affine(velocity, weight)
        xp = namespace(force, b, k)
        f = xp.asarray(force)
        # |C| below 1e-9 N/A: the current changes the force by < 2e-9 N over
        # [0, i_max], so any current is as good; take 0 (least power).
        tiny = xp.abs(k) < 1e-9
        raw = xp.where(tiny, 0.0, (f - b) / xp.where(tiny, 1.0, k))
        return xp.clip(raw, 0.0, i_max), f, b, k

    def _current(self, force, velocity, weight, i_max):
        """Nearest current in [0, i_max] and a clipped flag (no validation)."""
        current, f, b, k = self._nearest_current(force, velocity, weight, i_max)
        xp = namespace(current)
        achieved = b + current * k
        # "Clipped" = the returned current misses the request by more than the
        # round-trip tolerance of the API (1e-6 N, plus 1e-12 relative for
        # the rounding of B + I C at kN forces).
        clipped = xp.abs(achieved - f) > 1e-6 + 1e-12 * xp.abs(f)
        return current, clipped

    # -- the damper-model protocol (array level, any namespace) -----------
    state_names = AccelerationBranch.state_names
    state_reads_current = False

    @property
    def cache_key(self):
        """Everything the force computes with (see :class:`DamperModel`)."""
        return ("choi", self.coefficients, self.i_max, self.v_fit, self.extrapolation,
                self.beyond_slope)

    def with_branch(self, branch=None):
        """This model with a branch mechanism, as a :class:`DamperModel`.

        Parameters
        ----------
        branch : AccelerationBranch, optional
            Default ``AccelerationBranch()``; in a closed loop
            :func:`loop_branch` (no relay chatter at rest).

        Returns
        -------
        BranchedDamper
            State ``z``; its force blends the two curves by the branch weight.
        """
        return BranchedDamper(self, branch)

    def branch_force_xp(self, velocity, current, weight):
        """Force at an upper-curve weight in [0, 1] (array level, no validation)."""
        return self._force(velocity, current, weight)

    def branch_current_xp(self, force, velocity, weight):
        """Current in [0, i_max] for a force at an upper-curve weight (array level)."""
        return self._nearest_current(force, velocity, weight, self.i_max)[0]

    def derivative_xp(self, state, velocity, current):
        """Branch filter of the default branch mechanism (array level)."""
        return BranchedDamper(self).derivative_xp(state, velocity, current)

    def force_xp(self, state, velocity, current):
        """Force on the curves blended by the default branch mechanism (array level)."""
        return BranchedDamper(self).force_xp(state, velocity, current)

    def current_xp(self, force, velocity, state):
        """Inverse on the curves blended by the default branch mechanism (array level)."""
        return BranchedDamper(self).current_xp(force, velocity, state)

    # -- public API -------------------------------------------------------
    def force(self, velocity, current, branch="lower"):
        """Damper force in N (positive resisting extension).

        Parameters
        ----------
        velocity : float or array_like
            Piston velocity ``v_s - v_us`` in m/s (positive in extension).
        current : float or array_like
            Coil current in A, within [0, i_max].
        branch : {"lower", "upper", "positive", "negative"} or array_like
            Loop branch, or the weight in [0, 1] of the upper branch.

        Returns
        -------
        ndarray
            Force in N, broadcast shape of the arguments.

        Raises
        ------
        ValueError
            If the current is outside [0, i_max], or any argument is NaN, or
            the branch is unknown.
        """
        v = real_array(velocity, "velocity")
        i = self._check_current(current, self.i_max)
        w = _branch_weight(branch)
        with np.errstate(over="ignore", invalid="ignore"):
            return self._finite(self._force(v, i, w), v)

    def force_range(self, velocity, branch="lower", i_max=None):
        """Smallest and largest force available at a velocity.

        Parameters
        ----------
        velocity : float or array_like
            Piston velocity in m/s.
        branch : str or array_like, optional
            As in :meth:`force`.
        i_max : float, optional
            Largest current in A, default the damper's ``i_max``.

        Returns
        -------
        f_min, f_max : ndarray
            Force bounds in N over currents in [0, i_max].
        """
        i_max = self._check_i_max(i_max)
        v = real_array(velocity, "velocity")
        w = _branch_weight(branch)
        with np.errstate(over="ignore", invalid="ignore"):
            f0, f1 = self._force(v, 0.0, w), self._force(v, i_max, w)
        f0, f1 = self._finite(f0, v), self._finite(f1, v)
        return np.minimum(f0, f1), np.maximum(f0, f1)

    def current_for_force(self, force, velocity, branch="lower", i_max=None, *,
                          return_clipped=False):
        """Current giving a desired force (paper eq. 4), safely clipped.

        Solves ``F = B(v) + I C(v)`` for ``I``. Where the requested force is
        not achievable at that velocity, the nearest achievable current in
        [0, i_max] is returned (the force is affine in the current, so the
        nearest force is at an end); where ``|C(v)| < 1e-9 N/A`` (the
        denominator of eq. 4 passes through zero near +/-51 mm/s) the current
        has no effect and 0 A is returned.

        Parameters
        ----------
        force : float or array_like
            Desired damper force in N, F_MR convention.
        velocity : float or array_like
            Piston velocity in m/s.
        branch : str or array_like, optional
            As in :meth:`force`.
        i_max : float, optional
            Largest current in A, default the damper's ``i_max``.
        return_clipped : bool, optional
            Also return a boolean array, True where the force was not
            achievable (the current was clipped).

        Returns
        -------
        current : ndarray
            Current in A, in [0, i_max].
        clipped : ndarray of bool
            Only if ``return_clipped``.

        Raises
        ------
        ValueError
            If an argument is NaN, ``i_max`` is not positive, or the branch
            is unknown.
        """
        i_max = self._check_i_max(i_max)
        f = real_array(force, "force")
        v = real_array(velocity, "velocity")
        w = _branch_weight(branch)
        with np.errstate(over="ignore", invalid="ignore"):
            for part in self._affine(v, w):          # B(v) and C(v) must be numbers
                self._finite(part, v)
            current, clipped = self._current(f, v, w, i_max)
        return (current, clipped) if return_clipped else current

    # -- validation helpers -----------------------------------------------
    def _finite(self, values, velocity):
        """``values`` if finite; else a ``ValueError`` naming the velocity."""
        if not np.all(np.isfinite(values)):
            bad = np.broadcast_to(velocity, np.shape(values))[~np.isfinite(values)]
            raise ValueError(
                f"velocity {float(bad.ravel()[0]):.6g} m/s: the force of the "
                f"{self.extrapolation!r} extrapolation overflows the float range there")
        return values

    def _check_i_max(self, i_max):
        return self.i_max if i_max is None else positive(i_max, "i_max")

    @staticmethod
    def _check_current(current, i_max):
        i = real_array(current, "current")
        if np.any(i < 0) or np.any(i > i_max):
            raise ValueError(f"current must be within [0, {i_max}] A, got {current!r}")
        return i


def _tensordot(xp, matrix, stacked):
    """``matrix (4, 7)`` times ``stacked (7, ...)`` over the first axis, any namespace."""
    if stacked.ndim == 2:                   # (7, N): no reshapes
        out = xp.asarray(matrix) @ stacked
        return [out[k] for k in range(matrix.shape[0])]
    rows = xp.reshape(stacked, (stacked.shape[0], -1))
    out = xp.asarray(matrix) @ rows
    return [xp.reshape(out[k], stacked.shape[1:]) for k in range(matrix.shape[0])]


def _branch_weight(branch):
    """Upper-branch weight from a branch name or a weight array in [0, 1]."""
    if isinstance(branch, str):
        if branch not in _BRANCHES:
            raise ValueError(
                f"branch must be one of {sorted(_BRANCHES)} or a weight in [0, 1], "
                f"got {branch!r}")
        return _BRANCHES[branch]
    w = real_array(branch, "branch")
    if np.any(w < 0) or np.any(w > 1):
        raise ValueError(f"branch weight must be within [0, 1], got {branch!r}")
    return w


def loop_branch(model=None, car=None, *, tau=1e-3, margin=2.0):
    """Branch mechanism for a Choi damper inside a closed loop, free of relay chatter.

    At zero piston velocity the two curves of the Choi model are apart by
    ``dF = F_upper(0, i_max) - F_lower(0, i_max)`` (about 4.1 kN at 2 A).
    The branch follows the sign of the piston acceleration, and the force
    drives that acceleration back with ``a_rel = -F (1/m_s + 1/m_us)``: a
    positive feedback whose gain through the smooth branch weight is
    ``dF (1/m_s + 1/m_us) / (2 a_eps)``. Above 1 the damper acts as a
    relay and chatters at rest (kN force swings, and solver steps of
    microseconds). This returns an :class:`AccelerationBranch` whose blend
    scale ``a_eps`` makes that gain ``1 / margin``.

    Trade-off: the hysteresis is resolved for piston accelerations well above
    ``a_eps`` (about 115 m/s^2 for the paper's car, a fraction of what a road
    step produces); at smaller accelerations the damper follows the mean of
    its two curves.

    Parameters
    ----------
    model : ChoiPolynomialDamper, BranchedDamper or two-branch model, optional
        The damper model (an object with ``i_max`` and ``branch_force_xp``,
        see :class:`BranchedDamper`); default Choi, corrected coefficients.
    car : QuarterCarParams, optional
        Plant parameters (the body and wheel masses); the paper's by default.
    tau : float, optional
        Time constant of the acceleration filter (s), default 1 ms.
    margin : float, optional
        Gain margin of the branch feedback, >= 1; default 2.

    Returns
    -------
    AccelerationBranch
    """
    model = ChoiPolynomialDamper() if model is None else model
    model = BranchedDamper(model).model         # a two-branch model, or a TypeError
    p = QuarterCarParams.coerce(car, "car")
    margin = at_most(real(margin, "margin", low=1.0), 1e6, "margin")
    v, i = np.asarray(0.0), np.asarray(float(model.i_max))
    with np.errstate(all="ignore"):
        gap = float(model.branch_force_xp(v, i, 1.0) - model.branch_force_xp(v, i, 0.0))
    if not np.isfinite(gap):
        raise ValueError(f"model: the branch gap at rest is not finite ({gap!r})")
    a_eps = margin * abs(gap) * (1.0 / p.m_s + 1.0 / p.m_us) / 2.0
    return AccelerationBranch(tau=tau, a_eps=max(a_eps, 1e-3))

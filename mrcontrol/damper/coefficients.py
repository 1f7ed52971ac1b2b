"""Coefficients of the Choi polynomial MR-damper model (paper eqs. 1-3, Table 1).

The damper force on each branch of the hysteresis loop is a 6th-order
polynomial in the piston velocity whose coefficients are affine in the coil
current (paper eqs. 1-3)::

    F = sum_k (b_k + c_k I) v^k,   v in mm/s (inside the fit only)

The public interface is SI (m/s, N, A); the mm/s of the fit stays in the
private helpers :func:`_poly_mm` and :func:`_to_mm`.

Two coefficient sets are offered (see :data:`COEFFICIENT_SETS`):

``"printed"``
    Table 1 of the paper digit by digit.
``"corrected"`` (default)
    The same with ``b_4`` of the negative-acceleration (upper) branch changed
    from -1.63e-06 to +1.63e-06. The evidence is re-runnable with
    :func:`loop_closure_gap` and :func:`point_symmetry_residual`.
"""

from dataclasses import dataclass

import numpy as np

from ..blocks.checks import at_most, integer, positive, real, real_array

__all__ = [
    "ChoiCoefficients",
    "COEFFICIENT_SETS",
    "DEFAULT_COEFFICIENT_SET",
    "FIT_VELOCITY",
    "choi_coefficients",
    "loop_closure_gap",
    "point_symmetry_residual",
]

#: Peak piston velocity of the fitted test, 5 Hz and +/-5 mm: 2 pi 5 0.005 m/s.
FIT_VELOCITY = 2.0 * np.pi * 5.0 * 0.005

#: Name of the coefficient set used when none is given.
DEFAULT_COEFFICIENT_SET = "corrected"




@dataclass(frozen=True)
class ChoiCoefficients:
    """Coefficients b_k, c_k (k = 0..6) of the two branches, fit units.

    Units of the fit: force in N, velocity in mm/s, current in A, so ``b_k``
    is in N (mm/s)^-k and ``c_k`` in N A^-1 (mm/s)^-k.

    Attributes
    ----------
    name : str
        Set name, a key of :data:`COEFFICIENT_SETS`.
    b_lower, c_lower : tuple of float
        Positive-acceleration branch (lower curve of the loop).
    b_upper, c_upper : tuple of float
        Negative-acceleration branch (upper curve of the loop).
    description : str
        Where the values come from.
    """

    name: str
    b_lower: tuple
    c_lower: tuple
    b_upper: tuple
    c_upper: tuple
    description: str = ""

    def __post_init__(self):
        for field in ("name", "description"):
            if not isinstance(getattr(self, field), str):
                raise TypeError(f"{field} must be a string, got {getattr(self, field)!r}")
        for field in ("b_lower", "c_lower", "b_upper", "c_upper"):
            values = real_array(getattr(self, field), field)
            if values.shape != (7,):
                raise ValueError(f"{field} must hold 7 coefficients (k = 0..6), got shape "
                                 f"{values.shape}")
            object.__setattr__(self, field, tuple(float(v) for v in values))


_PRINTED = ChoiCoefficients(
    name="printed",
    b_lower=(-84.14, 2.8679, 0.0174, -9.86e-05, -1.49e-06, 1.89e-09, 3.79e-11),
    c_lower=(-1003.96, 13.0495, 0.1580, -2.97e-06, -8.18e-06, -6.15e-09, 1.39e-10),
    b_upper=(90.011, 3.0128, -0.0219, -1.20e-04, -1.63e-06, 2.61e-09, -3.69e-11),
    c_upper=(957.56, 11.734, -0.1380, 1.562e-04, 6.46e-06, -1.06e-08, -9.74e-11),
    description="Table 1 of the paper, as printed.",
)

_CORRECTED = ChoiCoefficients(
    name="corrected",
    b_lower=_PRINTED.b_lower,
    c_lower=_PRINTED.c_lower,
    b_upper=_PRINTED.b_upper[:4] + (+1.63e-06,) + _PRINTED.b_upper[5:],
    c_upper=_PRINTED.c_upper,
    description=("Table 1 with b_4 of the negative-acceleration branch read as "
                 "+1.63e-06 (sign lost in print): closes the loop at +/-157 mm/s."),
)

#: Available coefficient sets by name.
COEFFICIENT_SETS = {"printed": _PRINTED, "corrected": _CORRECTED}


def choi_coefficients(name=DEFAULT_COEFFICIENT_SET):
    """Return a coefficient set by name.

    Parameters
    ----------
    name : str or ChoiCoefficients, optional
        ``"corrected"`` (default) or ``"printed"``; a
        :class:`ChoiCoefficients` is returned unchanged.

    Returns
    -------
    ChoiCoefficients

    Raises
    ------
    ValueError
        If the name is unknown; the message lists the valid names.
    """
    return _coefficient_set(name, "name")


def _coefficient_set(value, argument):
    """A :class:`ChoiCoefficients` from a set name or itself; errors name ``argument``."""
    if isinstance(value, ChoiCoefficients):
        return value
    if not isinstance(value, str) or value not in COEFFICIENT_SETS:
        raise ValueError(
            f"{argument} must be one of {sorted(COEFFICIENT_SETS)} or a "
            f"ChoiCoefficients, got {value!r}")
    return COEFFICIENT_SETS[value]


#: Largest ``v_fit`` and check velocity (m/s): the degree-6 polynomials stay
#: far inside the float range up to it (the fit itself is for 0.157 m/s).
MAX_FIT_VELOCITY = 100.0


def _check_velocity(velocity):
    return at_most(positive(velocity, "velocity"), MAX_FIT_VELOCITY, "velocity")


def _finite_result(values, what):
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{what} overflow the float range; use currents of ordinary size")
    return values


def _to_mm(velocity):
    """Velocity m/s -> mm/s, the unit of the fit (private)."""
    return 1000.0 * velocity


def _poly_mm(coeffs, v_mm):
    """Evaluate sum_k coeffs[k] v_mm^k by Horner's rule (v in mm/s, private).

    Any array namespace (numpy, JAX): only ``*`` and ``+``.
    """
    out = 0.0 * v_mm + coeffs[-1]
    for c in coeffs[-2::-1]:
        out = out * v_mm + c
    return out


def loop_closure_gap(coefficients, current, velocity=FIT_VELOCITY):
    """Gap F_upper - F_lower at the ends of the fitted velocity range.

    A hysteresis loop is closed where the piston reverses, i.e. at the peak
    velocities +/-``velocity`` of the fitted 5 Hz, +/-5 mm test, so both
    branches must give (nearly) the same force there.

    Parameters
    ----------
    coefficients : str or ChoiCoefficients
        Coefficient set.
    current : float or array_like
        Coil current(s) in A.
    velocity : float, optional
        Piston velocity magnitude in m/s, in (0, 100]; default :data:`FIT_VELOCITY`.

    Returns
    -------
    ndarray
        Shape ``(2,) + shape(current)``: the gap in N at ``-velocity`` and at
        ``+velocity``.

    Examples
    --------
    >>> import numpy as np
    >>> from mrcontrol.damper import loop_closure_gap
    >>> bool(np.all(abs(loop_closure_gap("corrected", [0, 1, 2])) < 50))
    True
    >>> bool(np.all(abs(loop_closure_gap("printed", [0, 1, 2])) > 1900))
    True
    """
    coef = _coefficient_set(coefficients, "coefficients")
    i = real_array(current, "current")
    velocity = _check_velocity(velocity)
    gaps = []
    with np.errstate(over="ignore", invalid="ignore"):
        for v in (-velocity, velocity):
            v_mm = _to_mm(float(v))
            upper = _poly_mm(coef.b_upper, v_mm) + i * _poly_mm(coef.c_upper, v_mm)
            lower = _poly_mm(coef.b_lower, v_mm) + i * _poly_mm(coef.c_lower, v_mm)
            gaps.append(upper - lower)
    return _finite_result(np.stack(gaps), "the gaps at this current")


def point_symmetry_residual(coefficients, current, velocity=FIT_VELOCITY, points=201):
    """Largest departure from point symmetry, ``max |F_upper(v) + F_lower(-v)|``.

    A physical damper loop is point-symmetric, ``F_upper(v) = -F_lower(-v)``.

    Parameters
    ----------
    coefficients : str or ChoiCoefficients
        Coefficient set.
    current : float
        Coil current in A.
    velocity : float, optional
        Half-width in m/s of the velocity range checked, default
        :data:`FIT_VELOCITY`; in (0, 100].
    points : int, optional
        Number of velocities checked, 2 to 1e6.

    Returns
    -------
    float
        The residual in N.
    """
    coef = _coefficient_set(coefficients, "coefficients")
    i = real(current, "current")
    velocity = _check_velocity(velocity)
    v_mm = _to_mm(np.linspace(-velocity, velocity, integer(points, "points", low=2,
                                                            high=1_000_000)))
    with np.errstate(over="ignore", invalid="ignore"):
        upper = _poly_mm(coef.b_upper, v_mm) + i * _poly_mm(coef.c_upper, v_mm)
        lower_mirror = _poly_mm(coef.b_lower, -v_mm) + i * _poly_mm(coef.c_lower, -v_mm)
        residual = np.max(np.abs(upper + lower_mirror))
    return float(_finite_result(residual, "the forces at this current"))

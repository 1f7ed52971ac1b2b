"""Choi polynomial model: Table 1, coefficient sets, inverse, out-of-range policy."""

import numpy as np
import pytest

from mrcontrol.damper import (
    COEFFICIENT_SETS,
    FIT_VELOCITY,
    ChoiPolynomialDamper,
    choi_coefficients,
    loop_closure_gap,
    point_symmetry_residual,
)
from mrcontrol.damper.choi import _poly_mm, _to_mm

# Table 1 of the paper, typed digit by digit from the text.
TABLE1 = {
    "b_lower": ["-84.14", "2.8679", "0.0174", "-9.86e-05", "-1.49e-06", "1.89e-09", "3.79e-11"],
    "c_lower": ["-1003.96", "13.0495", "0.1580", "-2.97e-06", "-8.18e-06", "-6.15e-09",
                "1.39e-10"],
    "b_upper": ["90.011", "3.0128", "-0.0219", "-1.20e-04", "-1.63e-06", "2.61e-09",
                "-3.69e-11"],
    "c_upper": ["957.56", "11.734", "-0.1380", "1.562e-04", "6.46e-06", "-1.06e-08",
                "-9.74e-11"],
}


@pytest.mark.parametrize("field", sorted(TABLE1))
def test_printed_set_is_table1_digit_by_digit(field):
    # Exact equality: float(text) is how the literals were entered.
    assert getattr(COEFFICIENT_SETS["printed"], field) == tuple(float(s) for s in TABLE1[field])


def test_corrected_set_differs_only_in_upper_b4():
    p, c = COEFFICIENT_SETS["printed"], COEFFICIENT_SETS["corrected"]
    for field in TABLE1:
        a, b = getattr(p, field), getattr(c, field)
        diff = [k for k in range(7) if a[k] != b[k]]
        assert diff == ([4] if field == "b_upper" else [])
    assert c.b_upper[4] == -p.b_upper[4] == 1.63e-06


def test_default_is_corrected():
    assert ChoiPolynomialDamper().coefficients.name == "corrected"


def test_unknown_set_lists_valid_names():
    with pytest.raises(ValueError, match=r"\['corrected', 'printed'\]"):
        choi_coefficients("typo")
    with pytest.raises(ValueError, match="corrected"):
        ChoiPolynomialDamper("Printed")


@pytest.mark.parametrize("current", [0.0, 0.5, 1.0, 2.0])
def test_corrected_loop_closes_at_fit_ends(current):
    # Measured gaps: 28, 11, 7, 42 N at -157 mm/s and 11, 9, 6, 2 N at +157 mm/s;
    # "tens of newtons" -> 50 N bound, against about 2 kN for the printed set.
    gap = loop_closure_gap("corrected", current)
    assert np.all(np.abs(gap) < 50.0)
    printed = loop_closure_gap("printed", current)
    assert np.all(np.abs(printed) > 1900.0)


def test_point_symmetry_evidence():
    # Corrected residual (29-124 N over 0-2 A) is over 15x smaller than printed (~2 kN).
    for current in (0.0, 1.0, 2.0):
        corr = point_symmetry_residual("corrected", current)
        prin = point_symmetry_residual("printed", current)
        assert corr < 130.0 < 1900.0 < prin


def test_mm_per_second_is_private_and_correct():
    assert _to_mm(0.157) == pytest.approx(157.0)
    coef = COEFFICIENT_SETS["printed"].b_lower
    v = 123.4
    direct = sum(c * v**k for k, c in enumerate(coef))
    assert _poly_mm(coef, np.float64(v)) == pytest.approx(direct, rel=1e-12)
    # Public API in m/s: 0.1 m/s is 100 mm/s of the fit.
    d = ChoiPolynomialDamper("printed")
    expected = sum((b + 1.5 * c) * 100.0**k for k, (b, c) in enumerate(
        zip(COEFFICIENT_SETS["printed"].b_lower, COEFFICIENT_SETS["printed"].c_lower)))
    assert float(d.force(0.1, 1.5, "lower")) == pytest.approx(expected, rel=1e-12)


def test_force_vectorised_and_branch_aliases():
    d = ChoiPolynomialDamper()
    v = np.linspace(-0.15, 0.15, 7)[:, None]
    i = np.array([0.0, 1.0, 2.0])[None, :]
    f = d.force(v, i, "upper")
    assert f.shape == (7, 3)
    assert np.array_equal(d.force(v, i, "negative"), f)
    assert np.array_equal(d.force(v, i, "positive"), d.force(v, i, "lower"))
    assert np.allclose(d.force(v, i, 1.0), f)
    half = d.force(v, i, 0.5)
    assert np.allclose(half, 0.5 * (f + d.force(v, i, "lower")))


@pytest.mark.parametrize("bad", [-0.01, 2.01, np.nan])
def test_bad_current_raises(bad):
    with pytest.raises(ValueError, match="current"):
        ChoiPolynomialDamper().force(0.1, bad)


def test_nan_velocity_and_bad_branch_raise():
    d = ChoiPolynomialDamper()
    with pytest.raises(ValueError, match="velocity"):
        d.force([0.1, np.nan], 1.0)
    with pytest.raises(ValueError, match="branch"):
        d.force(0.1, 1.0, "middle")
    with pytest.raises(ValueError, match="branch"):
        d.force(0.1, 1.0, 1.5)
    with pytest.raises(ValueError, match="velocity"):
        d.current_for_force(100.0, np.nan)
    with pytest.raises(ValueError, match="extrapolation"):
        ChoiPolynomialDamper(extrapolation="linear")
    with pytest.raises(ValueError, match="beyond_slope"):
        ChoiPolynomialDamper(beyond_slope=-1.0)


def test_energy_per_cycle_positive_exact_branch():
    # 5 Hz, +/-5 mm, branch chosen from the exact acceleration sign.
    d = ChoiPolynomialDamper()
    w = 2 * np.pi * 5.0
    t = np.linspace(0.0, 0.2, 20001)
    v = 0.005 * w * np.cos(w * t)
    branch = np.where(-np.sin(w * t) > 0, 0.0, 1.0)
    energies = [np.trapezoid(d.force(v, i, branch) * v, t) for i in (0.0, 0.5, 1.0, 1.5, 2.0)]
    # Measured 4.38, 17.5, 30.6, 43.7, 56.8 J: positive and growing with current.
    assert energies[0] > 4.0
    assert np.all(np.diff(energies) > 10.0)


# -- inverse -------------------------------------------------------------

@pytest.mark.parametrize("branch", ["lower", "upper", 0.3])
def test_inverse_round_trip(branch):
    d = ChoiPolynomialDamper()
    v = np.linspace(-3 * FIT_VELOCITY, 3 * FIT_VELOCITY, 301)[:, None]
    i_true = np.linspace(0.0, 2.0, 11)[None, :]
    f = d.force(v, i_true, branch)
    i_back, clipped = d.current_for_force(f, v, branch, return_clipped=True)
    # Every force was produced by a current in range, so none is clipped and
    # the round trip is exact to rounding (1e-6 N asked; forces are < 1e4 N,
    # so rounding is ~1e-12 N except where C(v) ~ 0, where the force does not
    # depend on the current and any current reproduces it).
    assert not clipped.any()
    assert np.max(np.abs(d.force(v, i_back, branch) - f)) < 1e-6


def test_inverse_clips_to_nearest_and_flags():
    d = ChoiPolynomialDamper()
    v = 0.1
    f_min, f_max = d.force_range(v, "upper")
    i, clipped = d.current_for_force([f_max + 500.0, f_min - 500.0, 0.5 * (f_min + f_max)], v,
                                     "upper", return_clipped=True)
    hi = 2.0 if d.force(v, 2.0, "upper") > d.force(v, 0.0, "upper") else 0.0
    assert i[0] == hi and i[1] == 2.0 - hi
    assert clipped.tolist() == [True, True, False]
    # A smaller i_max clips there.
    assert d.current_for_force(f_max, v, "upper", i_max=1.0) == pytest.approx(1.0)


def test_inverse_safe_where_denominator_vanishes():
    d = ChoiPolynomialDamper()
    c = COEFFICIENT_SETS["corrected"].c_lower
    # Root of C_lower(v) near +50 mm/s, by bisection on the fit polynomial.
    lo, hi = 40.0, 60.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _poly_mm(c, lo) * _poly_mm(c, mid) > 0 else (lo, mid)
    v0 = 0.5 * (lo + hi) / 1000.0
    v = v0 + np.array([-1e-9, 0.0, 1e-9, 1e-6])
    i, clipped = d.current_for_force(np.full(4, 1500.0), v, "lower", return_clipped=True)
    # No division by ~0: a bound, and 0 A (least power) where the current has
    # no effect, whichever side the request is on (a quotient by a tiny C(v)
    # would give 2 A for one of the two signs, or NaN).
    assert np.all(np.isin(i, [0.0, 2.0]))
    assert clipped.all()  # 1.5 kN is not reachable where the current has no effect
    assert d.current_for_force([1500.0, -1500.0], v0, "lower").tolist() == [0.0, 0.0]


# -- out of range --------------------------------------------------------

@pytest.mark.parametrize("branch", ["lower", "upper"])
def test_out_of_range_finite_monotone_continuous(branch):
    d = ChoiPolynomialDamper()
    currents = np.linspace(0.0, 2.0, 21)[None, :]
    for sign in (1.0, -1.0):
        v = sign * np.linspace(FIT_VELOCITY, 10.0, 2000)[:, None]
        f = d.force(v, currents, branch)
        assert np.all(np.isfinite(f))
        # Strictly monotone: slope is the viscous beyond_slope (~1.6 kN s/m).
        assert np.all(sign * np.diff(f, axis=0) > 0)
        slope = np.diff(f, axis=0) / np.diff(v, axis=0)
        assert np.allclose(slope, d.beyond_slope, rtol=1e-6)
    # Continuous at the boundary (difference over 1e-9 m/s below 1e-4 N).
    eps = 1e-9
    for edge in (FIT_VELOCITY, -FIT_VELOCITY):
        assert np.all(np.abs(d.force(edge + eps, currents, branch)
                             - d.force(edge - eps, currents, branch)) < 1e-4)


def test_out_of_range_policies():
    v = np.array([0.3, 1.0, 3.0])
    hold = ChoiPolynomialDamper(extrapolation="hold")
    assert np.allclose(hold.force(v, 1.0, "upper"), hold.force(FIT_VELOCITY, 1.0, "upper"))
    raw = ChoiPolynomialDamper(extrapolation="polynomial")
    assert abs(float(raw.force(0.3, 0.0, "lower"))) > 1e4  # the divergence the policy avoids
    slope = ChoiPolynomialDamper(beyond_slope=500.0)
    assert float(slope.force(1.0, 0.0) - slope.force(0.5, 0.0)) == pytest.approx(250.0)
    # Default slope: zero-current secant of the corrected loop, about 1.6 kN s/m.
    assert ChoiPolynomialDamper().beyond_slope == pytest.approx(1613.3, abs=0.1)

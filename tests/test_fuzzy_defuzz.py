"""Defuzzifiers on hand-computed cases, and exactness against a fine-grid reference."""

import math

import numpy as np
import pytest

from mrcontrol.fuzzy import (
    MamdaniSystem,
    Rule,
    Trapezoidal,
    Triangular,
    defuzzify,
)
from mrcontrol.fuzzy.variables import LinguisticVariable
from mrcontrol.paper import paper_fuzzy_system

# Hand-computed cases.  Rounding of a handful of float operations: 1e-14 tolerance.
TOL = 1e-14


def test_triangle_all_methods():
    x, mu = [0.0, 1.0, 3.0], [0.0, 1.0, 0.0]
    assert defuzzify(x, mu, "centroid") == pytest.approx(4.0 / 3.0, abs=TOL)
    # area right of b is (3 - b)^2 / 4 = 3/4  ->  b = 3 - sqrt(3)
    assert defuzzify(x, mu, "bisector") == pytest.approx(3.0 - math.sqrt(3.0), abs=TOL)
    for m in ("mom", "som", "lom"):
        assert defuzzify(x, mu, m) == pytest.approx(1.0, abs=TOL)


def test_trapezoid_all_methods():
    x, mu = [0.0, 1.0, 2.0, 4.0], [0.0, 1.0, 1.0, 0.0]
    # areas 1/2, 1, 1 with centroids 2/3, 3/2, 8/3 -> moment 4.5, area 2.5
    assert defuzzify(x, mu, "centroid") == pytest.approx(1.8, abs=TOL)
    assert defuzzify(x, mu, "bisector") == pytest.approx(1.75, abs=TOL)
    assert defuzzify(x, mu, "mom") == pytest.approx(1.5, abs=TOL)
    assert defuzzify(x, mu, "som") == pytest.approx(1.0, abs=TOL)
    assert defuzzify(x, mu, "lom") == pytest.approx(2.0, abs=TOL)


def test_isolated_maxima_and_batch():
    x = [0.0, 1.0, 2.0, 3.0, 4.0]
    mu = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.5], [1.0, 0.0], [0.0, 0.0]])
    assert defuzzify(x, mu, "mom") == pytest.approx([2.0, 1.0], abs=TOL)
    assert defuzzify(x, mu, "som") == pytest.approx([1.0, 1.0], abs=TOL)
    assert defuzzify(x, mu, "lom") == pytest.approx([3.0, 1.0], abs=TOL)
    assert defuzzify(x, mu, "centroid")[0] == pytest.approx(2.0, abs=TOL)


def test_empty_set_gives_midpoint_and_bad_method():
    assert defuzzify([0.0, 4.0], [0.0, 0.0], "centroid") == 2.0
    assert defuzzify([0.0, 4.0], [0.0, 0.0], "mom", universe=(-1, 1)) == 0.0
    with pytest.raises(ValueError, match="centroid"):
        defuzzify([0.0, 1.0], [1.0, 1.0], "center")


def _one_rule_system(**kw):
    x = LinguisticVariable("x", (0, 1), {"A": Triangular(0, 1, 2)})
    y = LinguisticVariable("y", (0, 4), {"T": Trapezoidal(0, 1, 2, 4)})
    return MamdaniSystem([x], [y], [Rule({"x": "A"}, {"y": "T"})], **kw)


def test_engine_clip_at_half_hand_computed():
    # x = 0.5 fires at 0.5: set = trapezoid (0, .5, 3, 4) at height 0.5.
    # areas 0.125, 1.25, 0.25 with centroids 1/3, 1.75, 10/3 -> moment 3.0625, area 1.625
    fis = _one_rule_system()
    assert fis.evaluate(0.5) == pytest.approx(3.0625 / 1.625, abs=TOL)
    assert fis.evaluate(0.5, method="som") == pytest.approx(0.5, abs=TOL)
    assert fis.evaluate(0.5, method="lom") == pytest.approx(3.0, abs=TOL)
    assert fis.evaluate(0.5, method="mom") == pytest.approx(1.75, abs=TOL)
    # bisector: half area 0.8125 = 0.125 + 0.5 (b - 0.5)  ->  b = 1.875
    assert fis.evaluate(0.5, method="bisector") == pytest.approx(1.875, abs=TOL)


def test_engine_product_implication_is_scaling():
    # product implication scales the set: every method is scale-invariant
    fis = _one_rule_system(implication="prod")
    assert fis.evaluate(0.3) == pytest.approx(1.8, abs=TOL)
    assert fis.evaluate(0.3, method="bisector") == pytest.approx(1.75, abs=TOL)


def _fine_reference(fis, vs, vrel, n0=2 ** 12, refine=2 ** 14):
    """Centroid of the aggregated set from direct sampling of max_k min(a_k, mu_k(x)).

    Independent of the engine's candidate points.  Integration: on each grid
    cell the rule ``int f = h (f0 + f1) / 2`` and
    ``int x f = h/6 (f0 (2 x0 + x1) + f1 (x0 + 2 x1))`` is exact when f is
    linear there.  A cell containing kinks of total slope jump D has error at
    most D h^2 / 8 (and |x| <= 1 times that for the moment).  A kink makes
    the second difference at a neighbouring node at least D h / 2 (it is
    zero only for exactly cancelling kinks, a measure-zero event), so cells
    next to a node with |second difference| > 1e-13 are re-sampled with
    `refine` sub-cells.  With n0 = 2^12 cells on [-1, 1] (h = 2^-11) and
    refine = 2^14 the refined h is 2^-25; the output terms have slopes +-3,
    so D <= 6 per kink and there are at most 7 kinks per elementary interval
    (breakpoint, 2 cut points, 4 crossings), 6 intervals: total D <= 252.
    Area error <= 252 * 2^-50 / 8 = 2.8e-14, same for the moment, and the
    area is >= 0.125 (some rule fires at >= 0.5 on a term at least half
    inside the universe), so the centroid error is <= (2.8e-14 * 2) / 0.125
    = 4.5e-13.
    """
    out = fis.outputs[0]
    mfs = list(out.terms.values())
    strength = fis.firing_strengths(vs, vrel)
    levels = np.zeros(len(mfs))
    for r, s in zip(fis.structure().consequent[:, 0], strength):
        levels[r - 1] = max(levels[r - 1], s)

    def f(x):
        return np.max([np.minimum(a, mf(x)) for a, mf in zip(levels, mfs)], axis=0)

    x = np.linspace(-1.0, 1.0, n0 + 1)
    y = f(x)
    d2 = np.abs(y[:-2] - 2 * y[1:-1] + y[2:])
    flag = np.zeros(n0, bool)
    nodes = np.flatnonzero(d2 > 1e-13) + 1
    for off in (-2, -1, 0, 1):
        flag[np.clip(nodes + off, 0, n0 - 1)] = True
    area = moment = 0.0
    for j in range(n0):
        if flag[j]:
            xs = np.linspace(x[j], x[j + 1], refine + 1)
            ys = f(xs)
        else:
            xs, ys = x[j:j + 2], y[j:j + 2]
        h = np.diff(xs)
        area += np.sum(h * (ys[:-1] + ys[1:]) / 2)
        x0, x1 = xs[:-1], xs[1:]
        moment += np.sum(h / 6 * (ys[:-1] * (2 * x0 + x1) + ys[1:] * (x0 + 2 * x1)))
    return moment / area


def test_exact_centroid_against_fine_grid():
    fis = paper_fuzzy_system()
    rng = np.random.default_rng(1234)
    pts = np.vstack([rng.uniform(-1, 1, (6, 2)), [[-1.0, -1.0], [0.25, -0.4], [0.0, 0.0]]])
    got = fis.evaluate(pts[:, 0], pts[:, 1])
    ref = np.array([_fine_reference(fis, a, b) for a, b in pts])
    # engine error <= 1e-12 required; reference error bound 4.5e-13 (docstring)
    assert np.max(np.abs(got - ref)) <= 1e-12 + 4.5e-13

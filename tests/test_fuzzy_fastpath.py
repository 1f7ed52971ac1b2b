"""The compiled fast paths agree with the general exact path."""

import numpy as np
import pytest

from mrcontrol.fuzzy import (
    LinguisticVariable,
    MamdaniSystem,
    Rule,
    Trapezoidal,
    Triangular,
    evenly_spaced_triangles,
    paper_fuzzy_system,
)


def _general(fis, *args):
    """Evaluate with the fast paths switched off (general candidate-point path)."""
    saved, fis._fast = fis._fast, (None, None)
    try:
        return fis.evaluate(*args)
    finally:
        fis._fast = saved


def _shoulder_system():
    e = LinguisticVariable("e", (-2, 2), {"N": Trapezoidal(-2, -2, -1, 0),
                                           "Z": Triangular(-1, 0, 1.5),
                                           "P": Trapezoidal(0, 1.5, 2, 2)})
    d = evenly_spaced_triangles("d", (0, 1), ["lo", "hi"])
    u = LinguisticVariable("u", (0, 10), {"A": Trapezoidal(-1, 0, 2, 4),
                                           "B": Triangular(2, 5, 7),
                                           "C": Trapezoidal(5, 8, 10, 12)})
    rules = [Rule({"e": "N", "d": "lo"}, {"u": "A"}),
             Rule({"e": "Z"}, {"u": "B"}, weight=0.7),
             Rule({"e": "P", "d": "hi"}, {"u": "C"}),
             Rule({"e": "N", "d": "hi"}, {"u": "B"})]
    return MamdaniSystem([e, d], [u], rules)


def _unused_term_system():
    x = evenly_spaced_triangles("x", (0, 1), ["lo", "hi"])
    z = evenly_spaced_triangles("z", (0, 1), ["lo", "hi"])
    u = evenly_spaced_triangles("u", (-1, 1), ["A", "B", "C"])   # B is never a consequent
    rules = [Rule({"x": "lo", "z": "hi"}, {"u": "A"}), Rule({"x": "hi"}, {"u": "C"})]
    return MamdaniSystem([x, z], [u], rules)


def _prod_tnorm_system():
    e = evenly_spaced_triangles("e", (-1, 1), ["N", "Z", "P"])
    u = LinguisticVariable("u", (-1, 1), {"N": Trapezoidal(-1, -1, -0.5, 0),
                                           "Z": Triangular(-0.5, 0, 0.5),
                                           "P": Trapezoidal(0, 0.5, 1, 1)})
    return MamdaniSystem([e, evenly_spaced_triangles("f", (0, 1), ["a", "b"])], [u],
                         [Rule({"e": "N"}, {"u": "P"}), Rule({"e": "Z", "f": "b"}, {"u": "Z"}),
                          Rule({"e": "P", "f": "a"}, {"u": "N"}, weight=0.8)],
                         and_method="prod")


def _three_input_system():
    v = [evenly_spaced_triangles(n, (-1, 1), ["N", "Z", "P"]) for n in ("a", "b", "c")]
    u = evenly_spaced_triangles("u", (-1, 1), ["N", "Z", "P"])
    rules = [Rule({"a": i, "b": j, "c": k}, {"u": ["N", "Z", "P"][(n + m + o) % 3]})
             for n, i in enumerate("NZP") for m, j in enumerate("NZP")
             for o, k in enumerate("NZP")]
    return MamdaniSystem(v, [u], rules)


def test_generic_scalar_path_three_inputs():
    fis = _three_input_system()
    rng = np.random.default_rng(9)
    x = rng.uniform(-1.2, 1.2, (3, 300))
    ref = _general(fis, *x)
    np.testing.assert_allclose(fis.evaluate(*x), ref, rtol=0, atol=1e-13)
    scal = [fis.evaluate(*map(float, col)) for col in x.T]
    np.testing.assert_allclose(scal, ref, rtol=0, atol=1e-13)
    with pytest.raises(ValueError, match="'b' contains NaN"):
        fis.evaluate(0.1, float("nan"), 0.2)


@pytest.mark.parametrize("make", [paper_fuzzy_system, _shoulder_system, _unused_term_system,
                                  _prod_tnorm_system])
def test_fast_paths_match_general_path(make):
    fis = make()
    assert fis._fast[0] is not None and fis.scalar_function() is not None
    rng = np.random.default_rng(42)
    lo0, hi0 = fis.inputs[0].universe
    lo1, hi1 = fis.inputs[1].universe
    a = np.concatenate([rng.uniform(lo0 - 0.5, hi0 + 0.5, 3000),
                        fis.inputs[0].knots(), [lo0, hi0]])
    b = np.concatenate([rng.uniform(lo1 - 0.5, hi1 + 0.5, 3000),
                        np.resize(fis.inputs[1].knots(), a.size - 3000)])
    ref = _general(fis, a, b)
    # both paths are exact: they differ only by rounding (a few 1e-16)
    np.testing.assert_allclose(fis.evaluate(a, b), ref, rtol=0, atol=1e-13)
    scal = np.array([fis.evaluate(float(x), float(y)) for x, y in zip(a[:500], b[:500])])
    np.testing.assert_allclose(scal, ref[:500], rtol=0, atol=1e-13)


def test_batch_path_chunks_long_inputs():
    fis = paper_fuzzy_system()
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-1, 1, (2, 10000))   # longer than one chunk
    np.testing.assert_allclose(fis.evaluate(a, b), _general(fis, a, b), rtol=0, atol=1e-13)


def test_ineligible_systems_have_no_fast_path():
    fis = paper_fuzzy_system()
    for kw in ({"implication": "prod"}, {"aggregation": "sum"}, {"defuzzification": "mom"}):
        other = MamdaniSystem(fis.inputs, fis.outputs, fis.rules, **kw)
        assert other._fast == (None, None)
    # three terms overlapping on one interval
    u = LinguisticVariable("u", (0, 1), {"a": Triangular(0, 0.5, 1), "b": Triangular(0, 0.4, 1),
                                         "c": Triangular(0, 0.6, 1)})
    x = evenly_spaced_triangles("x", (0, 1), ["lo", "hi"])
    rules = [Rule({"x": "lo"}, {"u": "a"}), Rule({"x": "hi"}, {"u": "b"})]
    assert MamdaniSystem([x], [u], rules)._fast == (None, None)


@pytest.mark.parametrize("n_inputs", [2, 3])
def test_scalar_path_exactly_on_interior_vertical_edges(n_inputs):
    # interior vertical edges at 0.4 and 0.6: the value at the edge is the top (1)
    e = LinguisticVariable("e", (0, 1), {"lo": Trapezoidal(0, 0, 0.4, 0.4),
                                         "mid": Trapezoidal(0.2, 0.4, 0.6, 0.8),
                                         "hi": Trapezoidal(0.6, 0.6, 1, 1)})
    others = [evenly_spaced_triangles(n, (0, 1), ["a", "b"]) for n in "fg"[:n_inputs - 1]]
    u = evenly_spaced_triangles("u", (0, 1), ["A", "B", "C"])
    rules = [Rule({"e": lab, others[0].name: "a"}, {"u": out})
             for lab, out in (("lo", "A"), ("mid", "B"), ("hi", "C"))]
    fis = MamdaniSystem([e] + others, [u], rules)
    for x in (0.4, 0.6, 0.4000000001, 0.3999999999):
        args = [x] + [0.3] * (n_inputs - 1)
        assert fis.evaluate(*args) == pytest.approx(
            fis.evaluate(*[np.array([v]) for v in args])[0], abs=1e-13)

"""The compiled fast paths agree with the general exact path."""

import numpy as np
import pytest

from mrcontrol.fuzzy import (
    Gaussian,
    Gaussian2,
    LinguisticVariable,
    MamdaniSystem,
    MembershipFunction,
    Rule,
    Trapezoidal,
    Triangular,
    evenly_spaced_triangles,
)
from mrcontrol.paper import paper_fuzzy_system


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


def test_batch_path_chunks_long_inputs(monkeypatch):
    import mrcontrol.fuzzy.compiled as compiled

    monkeypatch.setattr(compiled, "_CHUNK", 4096)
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


# --------------------------------------------------------------- declared interface
def test_fast_paths_use_only_the_declared_interface():
    # a stand-in exposing nothing but the documented interface builds the same paths
    from mrcontrol.fuzzy.compiled import compile_fast_paths

    fis = _shoulder_system()

    class Declared:
        input_names = fis.input_names
        structure, fire, term_levels = fis.structure, fis.fire, fis.term_levels

    batch, scalar = compile_fast_paths(Declared())
    rng = np.random.default_rng(1)
    a, b = rng.uniform(-2.5, 2.5, 200), rng.uniform(-0.5, 1.5, 200)
    np.testing.assert_allclose(batch([a, b])[0], _general(fis, a, b), rtol=0, atol=1e-13)
    assert scalar(0.4, 0.3) == pytest.approx(_general(fis, 0.4, 0.3), abs=1e-13)


def test_structure_is_read_only_and_public_breakpoints():
    fis = _shoulder_system()
    st = fis.structure()
    assert st.antecedent.shape == (4, 2) and st.consequent.shape == (4, 1)
    assert st.weight.tolist() == [1.0, 0.7, 1.0, 1.0] and not st.is_or.any()
    assert st.consequent_terms[0].tolist() == [0, 1, 2] and st.n_rules == 4
    for arr in (st.antecedent, st.consequent, st.weight, st.is_or):
        with pytest.raises(ValueError):
            arr[0] = 0
    with pytest.raises(AttributeError):
        st.implication = "prod"
    n, z, p = fis.inputs[0].terms.values()
    assert n.abcd == (-2.0, -2.0, -1.0, 0.0) and n.vertical_edges == (-2.0,)
    assert z.abcd == (-1.0, 0.0, 0.0, 1.5) and z.vertical_edges == ()
    assert p.vertical_edges == (2.0,)


# --------------------------------------------------------------- evaluate_array (numpy)
def _or_not_gauss_system():
    g = LinguisticVariable("g", (-1, 1), {"lo": Gaussian(0.4, -1.0), "hi": Gaussian2(0.3, 0.2,
                                                                                      0.5, 0.6)})
    e = evenly_spaced_triangles("e", (-1, 1), ["N", "Z", "P"])
    u = evenly_spaced_triangles("u", (0, 2), ["A", "B", "C", "D"])
    rules = [Rule({"g": "lo", "e": "not Z"}, {"u": "A"}, connective="or", weight=0.9),
             Rule({"g": "hi", "e": "P"}, {"u": "D"}),
             Rule({"e": "Z"}, {"u": "B"}, weight=0.5),
             Rule({"g": "not lo", "e": "N"}, {"u": "C"}, connective="or")]
    return MamdaniSystem([g, e], [u], rules, and_method="prod", or_method="probor")


ARRAY_SYSTEMS = [paper_fuzzy_system, _shoulder_system, _unused_term_system, _prod_tnorm_system,
                 _three_input_system, _or_not_gauss_system]


def _edge_points(fis, n_random=2000, seed=7):
    """Random points well beyond the universes plus every knot, edge and infinity."""
    rng = np.random.default_rng(seed)
    cols = []
    for v in fis.inputs:
        lo, hi = v.universe
        special = np.concatenate([v.knots(), [lo - 1e-12, hi + 1e-12, lo - 3, hi + 3,
                                              -np.inf, np.inf]])
        cols.append(np.concatenate([rng.uniform(lo - 0.5, hi + 0.5, n_random),
                                    rng.permutation(np.resize(special, n_random))]))
    return cols


@pytest.mark.parametrize("make", ARRAY_SYSTEMS)
def test_evaluate_array_matches_evaluate_with_numpy(make):
    fis = make()
    pts = _edge_points(fis)
    ref = _general(fis, *pts)
    out = fis.evaluate_array(*pts)
    assert isinstance(out, np.ndarray) and out.shape == ref.shape and out.dtype == np.float64
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out, fis.evaluate(*pts), rtol=0, atol=1e-12)


def test_evaluate_array_shapes_dtypes_and_nan():
    fis = paper_fuzzy_system()
    a, b = np.linspace(-1, 1, 3)[:, None], np.linspace(-1, 1, 4)[None, :]
    out = fis.evaluate_array(a, b)
    assert out.shape == (3, 4)
    np.testing.assert_allclose(out, fis.evaluate(a, b), rtol=0, atol=1e-14)
    scalar = fis.evaluate_array(0.3, -0.2)
    assert scalar.shape == () and float(scalar) == pytest.approx(fis.evaluate(0.3, -0.2),
                                                                 abs=1e-15)
    assert fis.evaluate_array(np.array([0, 1]), 0).dtype == np.float64      # ints are cast
    assert fis.evaluate_array(np.zeros(0), np.zeros(0)).shape == (0,)
    f32 = fis.evaluate_array(np.float32([0.3]), np.float32([-0.2]))
    assert f32.dtype == np.float32 and abs(f32[0] - fis.evaluate(0.3, -0.2)) < 1e-6
    out = fis.evaluate_array(np.array([np.nan, 0.3, 0.1]), np.array([0.0, np.nan, 0.2]))
    assert np.isnan(out[:2]).all() and out[2] == pytest.approx(fis.evaluate(0.1, 0.2))


def test_evaluate_array_names_unsupported_features():
    fis = paper_fuzzy_system()
    for kw, match in (({"implication": "prod"}, "implication='prod'"),
                      ({"aggregation": "sum"}, "aggregation='sum'"),
                      ({"defuzzification": "bisector"}, "defuzzification='bisector'")):
        other = MamdaniSystem(fis.inputs, fis.outputs, fis.rules, **kw)
        with pytest.raises(ValueError, match=match):
            other.evaluate_array(0.1, 0.2)
    gauss_out = LinguisticVariable("C", (-1, 1), {k: Gaussian(0.3, c) for k, c in
                                                  zip(fis.outputs[0].labels,
                                                      np.linspace(-1, 1, 7))})
    with pytest.raises(ValueError, match="not piecewise linear"):
        MamdaniSystem(fis.inputs, [gauss_out], fis.rules).evaluate_array(0.1, 0.2)
    two = MamdaniSystem(fis.inputs, [fis.outputs[0], evenly_spaced_triangles(
        "D", (0, 1), ["a", "b"])], [Rule({"Vs": "NL"}, {"C": "PL", "D": "a"})])
    with pytest.raises(ValueError, match="2 outputs"):
        two.evaluate_array(0.1, 0.2)
    u = LinguisticVariable("u", (0, 1), {"a": Triangular(0, 0.5, 1), "b": Triangular(0, 0.4, 1),
                                         "c": Triangular(0, 0.6, 1)})
    x = evenly_spaced_triangles("x", (0, 1), ["lo", "hi"])
    with pytest.raises(ValueError, match="more than two output terms"):
        MamdaniSystem([x], [u], [Rule({"x": "lo"}, {"u": "a"})]).evaluate_array(0.1)

    class Bump(MembershipFunction):          # numpy-only user term
        params, piecewise_linear = (0.0,), False

        def __call__(self, x):
            return np.exp(-np.asarray(x, dtype=float) ** 2)

    y = LinguisticVariable("y", (-1, 1), {"b": Bump(), "z": Triangular(-1, 0, 1)})
    with pytest.raises(TypeError, match="term 'b' of input 'y'.*no array-API form"):
        MamdaniSystem([y], [x], [Rule({"y": "b"}, {"x": "lo"})]).evaluate_array(0.1)
    with pytest.raises(TypeError, match="takes 2 inputs"):
        fis.evaluate_array(0.1)


def test_evaluate_array_with_a_strict_array_namespace():
    xps = pytest.importorskip("array_api_strict")
    fis = _or_not_gauss_system()
    pts = _edge_points(fis, n_random=300)
    out = fis.evaluate_array(*[xps.asarray(p) for p in pts])
    np.testing.assert_allclose(np.asarray(out), fis.evaluate(*pts), rtol=0, atol=1e-12)


# --------------------------------------------------------------- evaluate_array (jax)
@pytest.mark.parametrize("make", [paper_fuzzy_system, _shoulder_system, _or_not_gauss_system])
def test_evaluate_array_jitted_with_jax(make):
    jax = pytest.importorskip("jax")
    fis = make()
    pts = _edge_points(fis, n_random=1000, seed=3)
    x64_before = jax.config.jax_enable_x64
    with jax.enable_x64(True):
        f = jax.jit(lambda *xs: fis.evaluate_array(*xs))
        out = f(*[jax.numpy.asarray(p) for p in pts])
        assert out.dtype == jax.numpy.float64 and out.shape == pts[0].shape
        np.testing.assert_allclose(np.asarray(out), fis.evaluate(*pts), rtol=0, atol=1e-12)
        nan = f(*[jax.numpy.asarray([np.nan, 0.1])] * len(pts))
        assert np.isnan(np.asarray(nan)[0]) and np.isfinite(np.asarray(nan)[1])
    assert jax.config.jax_enable_x64 == x64_before       # not flipped globally


@pytest.mark.parametrize("make", [paper_fuzzy_system, _or_not_gauss_system])
def test_evaluate_array_gradient_matches_finite_differences(make):
    jax = pytest.importorskip("jax")
    fis = make()
    rng = np.random.default_rng(5)
    pts = [rng.uniform(v.universe[0] + 0.01, v.universe[1] - 0.01, 40) for v in fis.inputs]
    h = 1e-6
    with jax.enable_x64(True):
        grad = jax.jit(jax.vmap(jax.grad(lambda *xs: fis.evaluate_array(*xs),
                                         argnums=tuple(range(len(pts))))))
        g = np.array(grad(*[jax.numpy.asarray(p) for p in pts]))
    for i in range(len(pts)):
        up = [p + h * (j == i) for j, p in enumerate(pts)]
        dn = [p - h * (j == i) for j, p in enumerate(pts)]
        fd = (fis.evaluate(*up) - fis.evaluate(*dn)) / (2 * h)
        np.testing.assert_allclose(g[i], fd, rtol=1e-6, atol=1e-7)
        assert np.abs(g[i]).max() > 0


@pytest.mark.parametrize("shuffle, weighted, t_norm", [(False, False, "min"), (True, False, "min"),
                                                      (True, True, "min"), (True, True, "prod")])
def test_a_grid_rule_base_fires_as_the_general_path(shuffle, weighted, t_norm):
    # A full 5 x 5 table (in or out of grid order, weighted or not) is fired as one
    # broadcast t-norm; the rule-by-rule gathers must give the same strengths.
    from mrcontrol.fuzzy import Rule

    fis = paper_fuzzy_system()
    rng = np.random.default_rng(3)
    rules = list(fis.rules)
    if shuffle:
        rules = [rules[k] for k in rng.permutation(len(rules))]
    weights = rng.uniform(0.2, 1.0, len(rules)) if weighted else np.ones(len(rules))
    rules = [Rule(r.antecedent, r.consequent, weight=float(w)) for r, w in zip(rules, weights)]
    grid = MamdaniSystem(fis.inputs, fis.outputs, rules, and_method=t_norm)
    assert grid._firing._grid is not None
    a, b = rng.uniform(-1.2, 1.2, (2, 3000))
    flat = [np.clip(a, -1, 1), np.clip(b, -1, 1)]
    strengths = grid.fire(flat)
    grid._firing._grid = None                       # the general, rule-by-rule path
    np.testing.assert_array_equal(grid.fire(flat), strengths)


def test_a_rule_base_with_a_missing_cell_is_not_a_grid():
    fis = paper_fuzzy_system()
    partial = MamdaniSystem(fis.inputs, fis.outputs, list(fis.rules)[:-1])
    assert partial._firing._grid is None


def test_evaluate_array_keeps_the_small_coefficients_of_a_narrow_term():
    # Rounding-level coefficients are dropped relative to their own polynomial:
    # a term 1e-4 wide in a universe of 1e6 has coefficients ~1e-8 that are real
    # (against the universe's largest, they would look like rounding).
    e = evenly_spaced_triangles("e", (-1, 1), ["N", "P"])
    y = LinguisticVariable("y", (0.0, 1e6), {"narrow": Triangular(0.0, 1e-4, 2e-4),
                                               "wide": Triangular(1e-4, 5e5, 1e6)})
    fis = MamdaniSystem([e], [y], [Rule({"e": "N"}, {"y": "narrow"}),
                                   Rule({"e": "P"}, {"y": "wide"})])
    x = np.linspace(-1.0, 1.0, 41)
    exact = _general(fis, x)
    assert exact[0] == pytest.approx(1e-4, rel=1e-9)          # only the narrow term
    np.testing.assert_allclose(fis.evaluate_array(x, xp=np), exact, rtol=1e-9, atol=1e-12)


# ------------------------------------------------- derivative-friendly min/max (jax)
@pytest.mark.parametrize("make", [paper_fuzzy_system, _shoulder_system, _or_not_gauss_system])
def test_jax_values_unchanged_by_the_one_select_min_max(make, monkeypatch):
    # jaxops only changes derivatives: the values, jitted and through jax.jvp, are the
    # bit-for-bit values of JAX's own minimum/maximum/clip
    jax = pytest.importorskip("jax")
    from mrcontrol.fuzzy import arrayeval, jaxops

    fis = make()
    pts = _edge_points(fis, n_random=500, seed=7)
    with jax.enable_x64(True):
        xs = [jax.numpy.asarray(p) for p in pts]
        ones = tuple(jax.numpy.ones_like(x) for x in xs)

        def run():
            jitted = jax.jit(lambda *a: fis.evaluate_array(*a))(*xs)
            eager = fis.evaluate_array(*xs)
            jvp = jax.jvp(lambda *b: fis.evaluate_array(*b), tuple(xs), ones)   # eager
            return [np.asarray(v) for v in (jitted, eager, *jvp)]

        assert isinstance(jaxops.derivative_friendly(jax.numpy), jaxops._JaxOps)
        new = run()
        monkeypatch.setattr(arrayeval, "derivative_friendly", lambda xp: xp)
        old = run()
    for a, b in zip(new[:3], old[:3]):          # jitted, eager, primal of the jvp
        np.testing.assert_array_equal(a, b)
    new_t, old_t = new[3], old[3]
    # the tangents differ only at ties (kinks: JAX splits them evenly, jaxops takes
    # one side); at random points they agree to rounding
    n = 500
    np.testing.assert_allclose(new_t[:n], old_t[:n], rtol=1e-12, atol=1e-12)
    assert np.isfinite(new_t[:n]).all() and np.abs(new_t[:n]).max() > 0
    assert jaxops.derivative_friendly(np) is np


def test_jax_gradient_through_the_fuzzy_controller_matches_central_differences():
    # d F_desired / d (vs_scale, vrel_scale, force_scale) of the controller block's
    # output function under jax.jacfwd (metric_gradient's default mode; jax.grad is
    # tested above) against central differences of its numpy path. The output is
    # piecewise polynomial and the points random (no kink within the step); with the
    # relative step 1e-6, truncation is ~1e-12 and rounding ~1e-10 of each column's scale
    jax = pytest.importorskip("jax")
    from mrcontrol import fuzzy_controller

    ctrl = fuzzy_controller()
    keys = list(ctrl.params)
    theta = np.array([0.5, 1.0, 1500.0])
    rng = np.random.default_rng(11)
    u = rng.uniform(-0.7, 0.7, (2, 60))
    with jax.enable_x64(True):
        def force(t):
            return ctrl.outfcn(0.0, None, jax.numpy.asarray(u), dict(zip(keys, t)))[0]

        fwd = np.asarray(jax.jit(jax.jacfwd(force))(theta))
    fd = np.empty_like(fwd)
    for i in range(3):
        h = 1e-6 * theta[i]
        up, dn = theta.copy(), theta.copy()
        up[i] += h
        dn[i] -= h
        fd[:, i] = (ctrl.outfcn(0.0, None, u, dict(zip(keys, up)))[0]
                    - ctrl.outfcn(0.0, None, u, dict(zip(keys, dn)))[0]) / (2 * h)
    for i in range(3):
        scale = np.abs(fd[:, i]).max()
        assert scale > 0
        np.testing.assert_allclose(fwd[:, i], fd[:, i], rtol=0, atol=1e-8 * scale)

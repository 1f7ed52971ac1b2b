"""The paper's controller: rule table, symmetry, bounds, clamping, block, scikit-fuzzy."""

import control
import numpy as np
import pytest

from mrcontrol.paper import (
    PAPER_OUTPUT_LABELS,
    PAPER_RULE_TABLE,
    fuzzy_controller,
    paper_fuzzy_system,
)


def test_rule_table_is_antisymmetric():
    # f(-vs, -vrel) = -f(vs, vrel) needs rule(i, j) = -rule(4 - i, 4 - j)
    neg = {lab: PAPER_OUTPUT_LABELS[6 - k] for k, lab in enumerate(PAPER_OUTPUT_LABELS)}
    for i in range(5):
        for j in range(5):
            assert PAPER_RULE_TABLE[i][j] == neg[PAPER_RULE_TABLE[4 - i][4 - j]]


def test_rule_numbering_follows_paper():
    rb = paper_fuzzy_system().rules
    assert len(rb) == 25
    assert rb[1].antecedent == {"Vs": "NL", "Vrel": "NS"} and rb[1].consequent == {"C": "PM"}
    assert rb[23].antecedent == {"Vs": "PL", "Vrel": "PS"} and rb[23].consequent == {"C": "NM"}


def test_surface_antisymmetric_and_bounded():
    fis = paper_fuzzy_system()
    rng = np.random.default_rng(3)
    vs, vrel = rng.uniform(-1.2, 1.2, (2, 2000))
    f = fis.evaluate(vs, vrel)
    # the default terms are exact mirror images, so only rounding differs
    np.testing.assert_allclose(fis.evaluate(-vs, -vrel), -f, rtol=0, atol=1e-14)
    # centroid of a set inside [-1, 1]; outer terms are half inside: |C| <= 8/9
    assert np.all(np.abs(f) <= 8.0 / 9.0 + 1e-14)
    assert fis.evaluate(0.0, 0.0) == 0.0


def test_clamping_at_and_beyond_the_edges():
    fis = paper_fuzzy_system()
    corner = fis.evaluate(1.0, 1.0)
    # at the edge only rule 25 (PL, PL -> NL) fires, at full strength: centroid of the
    # half triangle [-1, -2/3] = -1 + (1/3) / 3 = -8/9.  Not zero (an anchor bug).
    assert corner == pytest.approx(-8.0 / 9.0, abs=1e-15)
    for v in (1.0 + 1e-12, 1.5, 1e6, np.inf):
        assert fis.evaluate(v, v) == corner
        assert fis.evaluate(-v, -v) == -corner
    edge = fis.evaluate(np.array([1.0, 3.0]), np.array([0.3, 0.3]))
    assert edge[0] == edge[1] != 0.0


def test_controller_block_signals_and_sign():
    ctrl = fuzzy_controller()
    assert isinstance(ctrl, control.NonlinearIOSystem)
    assert ctrl.name == "controller"
    assert ctrl.input_labels == ["v_s", "v_rel"] and ctrl.output_labels == ["F_desired"]
    assert ctrl.nstates == 0
    # body moving down, damper compressing -> C PL -> push body up -> F_desired < 0
    y = ctrl.output(0, [], [-0.5, -1.0])
    assert y.shape == (1,)
    assert y[0] == pytest.approx(-1500 * 8.0 / 9.0, rel=1e-14)
    assert ctrl.output(0, [], [-0.25, -0.5])[0] < 0


def test_controller_broadcasts_over_batch():
    ctrl = fuzzy_controller(vs_scale=0.4, vrel_scale=0.8, force_scale=1000.0)
    rng = np.random.default_rng(11)
    u = rng.uniform(-1, 1, (2, 50))
    yb = ctrl.outfcn(0.0, np.zeros((0, 50)), u, {})   # output() would flatten u
    assert yb.shape == (1, 50)
    ys = np.array([ctrl.output(0, [], u[:, n])[0] for n in range(50)])
    np.testing.assert_allclose(yb[0], ys, rtol=0, atol=1e-12)  # scalar and batch paths
    np.testing.assert_allclose(
        yb[0], -1000.0 * paper_fuzzy_system().evaluate(u[0] / 0.4, u[1] / 0.8), atol=1e-12)


def test_controller_validates():
    with pytest.raises(ValueError, match="force_scale must be > 0"):
        fuzzy_controller(force_scale=-1)
    for bad in ("0.5", True, None):
        with pytest.raises(TypeError, match="vs_scale must be a real number"):
            fuzzy_controller(vs_scale=bad)
    with pytest.raises(ValueError, match="vrel_scale must be finite"):
        fuzzy_controller(vrel_scale=np.inf)
    with pytest.raises(TypeError, match="MamdaniSystem with 2 inputs"):
        fuzzy_controller(system="fis")
    # A dead sensor gives an invalid command (NaN) for a fail-safe, as under JAX.
    assert np.isnan(fuzzy_controller().output(0, [], [np.nan, 0.0])).all()
    batch = fuzzy_controller().outfcn(0, None, np.array([[np.nan, 0.1], [0.0, 0.0]]), {})
    assert np.isnan(batch[0, 0]) and np.isfinite(batch[0, 1])


def test_controller_declares_feedthrough_ranges_and_rebuild():
    ctrl = fuzzy_controller(vs_scale=0.4, vrel_scale=0.8, force_scale=1000.0, name="flc")
    info = ctrl.mrcontrol
    assert info.feedthrough == {"F_desired": ("v_s", "v_rel")} and info.array_api
    assert info.param_ranges == {f"flc_{k}": {"low": 0.0, "low_open": True}
                                 for k in ("vs_scale", "vrel_scale", "force_scale")}
    assert set(ctrl.params) == set(info.param_ranges)
    again = info.rebuild("controller")
    assert again.name == "controller"
    assert again.params == {"controller_vs_scale": 0.4, "controller_vrel_scale": 0.8,
                            "controller_force_scale": 1000.0}
    u = [0.1, -0.3]
    assert again.output(0, [], u)[0] == ctrl.output(0, [], u)[0]
    y = again.outfcn(0.0, None, np.array(u), {"controller_vs_scale": 0.2})
    assert y[0] != ctrl.output(0, [], u)[0]                     # the new key is used
    # the key describes what the function captures besides its parameters: the system
    assert info.key == again.mrcontrol.key == fuzzy_controller().mrcontrol.key
    other = fuzzy_controller(system=paper_fuzzy_system(defuzzification="mom"))
    assert other.mrcontrol.key != info.key


def test_controller_takes_per_column_parameter_arrays():
    ctrl = fuzzy_controller()
    rng = np.random.default_rng(4)
    u = rng.uniform(-1, 1, (2, 30))
    scales = {"controller_vs_scale": rng.uniform(0.2, 0.8, 30),
              "controller_vrel_scale": rng.uniform(0.5, 1.5, 30),
              "controller_force_scale": rng.uniform(500, 2000, 30)}
    y = ctrl.outfcn(0.0, None, u, scales)
    assert y.shape == (1, 30)
    for n in (0, 7, 29):
        one = fuzzy_controller(*(scales[f"controller_{k}"][n] for k in
                                 ("vs_scale", "vrel_scale", "force_scale")))
        assert y[0, n] == pytest.approx(one.output(0, [], u[:, n])[0], rel=1e-13)


def test_controller_runs_under_jax_jit_scan_and_grad():
    jax = pytest.importorskip("jax")
    jnp = jax.numpy
    ctrl = fuzzy_controller()
    rng = np.random.default_rng(6)
    u = rng.uniform(-1.2, 1.2, (8, 2, 16))            # 8 steps of a 16-column batch
    vs = rng.uniform(0.3, 0.7, 16)
    with jax.enable_x64(True):
        def step(carry, uk):
            y = ctrl.outfcn(0.0, None, uk, {"controller_vs_scale": carry})
            return carry, y

        @jax.jit
        def run(vs, u):
            return jax.lax.scan(step, vs, u)[1]

        ys = np.asarray(run(jnp.asarray(vs), jnp.asarray(u)))
        assert ys.shape == (8, 1, 16)
        for k in (0, 7):
            ref = ctrl.outfcn(0.0, None, u[k], {"controller_vs_scale": vs})
            np.testing.assert_allclose(ys[k], ref, rtol=1e-13, atol=1e-10)
        total = jax.jit(jax.grad(lambda v: jnp.sum(
            ctrl.outfcn(0.0, None, jnp.asarray(u[0]), {"controller_vs_scale": v}))))
        h = 1e-6
        fd = (ctrl.outfcn(0.0, None, u[0], {"controller_vs_scale": 0.5 + h}).sum()
              - ctrl.outfcn(0.0, None, u[0], {"controller_vs_scale": 0.5 - h}).sum()) / (2 * h)
        assert float(total(0.5)) == pytest.approx(fd, rel=1e-6)
        # numpy signals with traced parameters, and traced signals with numpy parameters
        mixed = jax.jit(lambda v: ctrl.outfcn(0.0, None, u[0], {"controller_vs_scale": v}))
        np.testing.assert_allclose(np.asarray(mixed(jnp.asarray(vs))), ys[0], rtol=1e-13)
        mixed = jax.jit(lambda uk: ctrl.outfcn(0.0, None, uk, {"controller_vs_scale": vs}))
        np.testing.assert_allclose(np.asarray(mixed(jnp.asarray(u[0]))), ys[0], rtol=1e-13)
        y1 = ctrl.outfcn(0.0, None, jnp.asarray([np.nan, 0.1]), {})
        assert y1.shape == (1,) and np.isnan(float(y1[0]))       # NaN in, NaN out


# scikit-fuzzy 0.5.0 calls np.maximum with 3 positional arguments (deprecated in numpy 2)
@pytest.mark.filterwarnings("ignore::DeprecationWarning:skfuzzy")
def test_agrees_with_scikit_fuzzy_on_a_fine_universe():
    fuzz = pytest.importorskip("skfuzzy")
    sk = pytest.importorskip("skfuzzy.control")
    fis = paper_fuzzy_system()
    ants = []
    for v in fis.inputs:
        a = sk.Antecedent(np.linspace(-1, 1, 2001), v.name)
        for lab, mf in v.terms.items():
            a[lab] = fuzz.trimf(a.universe, list(mf.params))
        ants.append(a)
    c = sk.Consequent(np.linspace(-1, 1, 20001), "C")
    for lab, mf in fis.outputs[0].terms.items():
        c[lab] = fuzz.trimf(c.universe, list(mf.params))
    rules = [sk.Rule(ants[0][r.antecedent["Vs"]] & ants[1][r.antecedent["Vrel"]],
                     c[r.consequent["C"]]) for r in fis.rules]
    sim = sk.ControlSystemSimulation(sk.ControlSystem(rules))
    rng = np.random.default_rng(5)
    for vs, vrel in rng.uniform(-1, 1, (10, 2)):
        sim.input["Vs"], sim.input["Vrel"] = vs, vrel
        sim.compute()
        # skfuzzy samples the output on h = 1e-4 and misses crossing kinks: its
        # error is O(h^2 * slope jump / area) ~ 1e-7; measured 1e-8
        assert sim.output["C"] == pytest.approx(fis.evaluate(vs, vrel), abs=1e-6)


def test_controller_inside_interconnect():
    # a pass-through block feeding the controller: the merged params must not clash
    src = control.nlsys(None, lambda t, x, u, p: u, inputs=["a", "b"], outputs=["v_s", "v_rel"],
                        name="src", params={"k": 1.0})
    loop = control.interconnect([src, fuzzy_controller()], inputs=["a", "b"],
                                outputs=["F_desired"])
    y = loop.output(0, [], [-0.5, -1.0])
    assert y[0] == pytest.approx(-1500 * 8.0 / 9.0, rel=1e-14)

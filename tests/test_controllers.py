import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import (
    CONTROLLERS,
    add_controller,
    closed_loop,
    constant_current,
    groundhook,
    hybrid_skyhook_groundhook,
    lqr_controller,
    make_controller,
    pid_controller,
    sh_add,
    simulate,
    skyhook,
)
from mrcontrol.controllers import lqr_gains, skyhook_on_off

RNG = np.random.default_rng(3)
SIGNALS = {name: RNG.normal(scale=scale, size=400) for name, scale in
           [("v_s", 0.3), ("v_us", 0.8), ("v_rel", 0.8), ("a_s", 5.0)]}


def _law(block, **signals):
    u = np.array([signals[name] for name in block.input_labels]).reshape(-1, 400)
    return block.outfcn(0.0, np.zeros((0, 400)), u, block.params)[0]


def test_on_off_skyhook_switches_where_its_law_says():
    s = SIGNALS
    switch = s["v_s"] * s["v_rel"]
    np.testing.assert_array_equal(_law(skyhook_on_off(i_max=1.5, i_min=0.2, width=0.0), **s),
                                  np.where(switch >= 0, 1.5, 0.2))
    # The smooth switch is the exact one beyond 3 widths: tanh(3) leaves
    # (1 - tanh 3)/2 = 0.25 % of the current range.
    smooth = _law(skyhook_on_off(i_max=1.5, i_min=0.2, width=1e-3), **s)
    far = np.abs(switch) > 3e-3
    np.testing.assert_allclose(smooth[far], np.where(switch >= 0, 1.5, 0.2)[far],
                               atol=0.0025 * 1.3)
    assert np.any(~far) and np.all((smooth >= 0.2) & (smooth <= 1.5))


def test_exact_switch_survives_per_column_widths():
    from mrcontrol.controllers.semiactive import _indicator
    out = _indicator(np.array([0.0, 0.0, -1.0]), np.array([0.0, 1e-3, 0.0]),
                    exact_on_zero=True)
    np.testing.assert_array_equal(out, [1.0, 0.5, 0.0])


def test_add_switches_on_body_acceleration_times_piston_velocity():
    s = SIGNALS
    np.testing.assert_array_equal(_law(add_controller(width=0.0), **s),
                                  np.where(s["a_s"] * s["v_rel"] > 0, 2.0, 0.0))


def test_sh_add_is_skyhook_at_low_and_add_at_high_frequency():
    s = SIGNALS
    alpha = 2 * np.pi * 2.0
    out = _law(sh_add(alpha=alpha, width=0.0), **s)
    low = s["a_s"] ** 2 <= alpha**2 * s["v_s"] ** 2
    expected = np.where(low, s["v_s"] * s["v_rel"] > 0, s["a_s"] * s["v_rel"] > 0) * 2.0
    np.testing.assert_array_equal(out, expected)
    assert 0 < low.sum() < low.size          # both regimes occur in the sample


def test_continuous_laws_ask_only_for_dissipative_forces():
    s = SIGNALS
    exact = [skyhook(2500.0, width=0.0), groundhook(1200.0, width=0.0),
             hybrid_skyhook_groundhook(3000.0, 0.5, width=0.0)]
    for block in exact:
        force = _law(block, **s)
        assert np.all(force * s["v_rel"] >= 0)        # never asks the damper to push
        assert np.any(force != 0)
    ideal = np.where(s["v_s"] * s["v_rel"] > 0, 2500.0 * s["v_s"], 0.0)
    np.testing.assert_allclose(_law(exact[0], **s), ideal)
    # The smooth condition is the exact one beyond three widths (0.25 %).
    far = np.abs(s["v_s"] * s["v_rel"]) > 3e-3
    np.testing.assert_allclose(_law(skyhook(2500.0), **s)[far], ideal[far],
                               atol=0.0025 * 2500.0 * np.abs(s["v_s"]).max())
    # The hybrid law is skyhook at alpha = 1 and groundhook at alpha = 0.
    np.testing.assert_allclose(_law(hybrid_skyhook_groundhook(2500.0, 1.0), **s),
                               _law(skyhook(2500.0), **s))
    np.testing.assert_allclose(_law(hybrid_skyhook_groundhook(1200.0, 0.0), **s),
                               _law(groundhook(1200.0), **s))


def test_parameters_are_prefixed_and_overridable():
    block = skyhook(2000.0)
    assert block.params == {"controller_c_sky": 2000.0, "controller_width": 1e-3}
    s = SIGNALS
    u = np.array([s["v_s"], s["v_rel"]])
    doubled = block.outfcn(0.0, None, u, {"controller_c_sky": 4000.0})[0]
    np.testing.assert_allclose(doubled, 2 * _law(block, **s))


def test_lqr_gains_are_those_of_control_lqr_and_stabilise():
    k = lqr_gains(seat_acceleration=1.0, suspension_travel=1e4, force=1e-6)
    assert k.shape == (6,) and np.all(np.isfinite(k))
    from mrcontrol.controllers.linear import _deflection_model
    _, _, _, a_z, b_z = _deflection_model(None)
    assert np.all(np.linalg.eigvals(a_z - b_z @ k[None, :]).real < 0)
    # The deflection coordinates keep the passive dynamics: same eigenvalues.
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(a_z)),
                               np.sort_complex(np.linalg.eigvals(
                                   mrcontrol.passive_statespace().A)), rtol=1e-9)


def test_pid_is_a_dynamic_block_with_named_states():
    pid = pid_controller("v_s", kp=1000.0, ki=10.0, kd=5.0)
    assert pid.state_labels == ["integral", "filtered"]
    assert pid.output_labels == ["F_desired"]
    with pytest.raises(ValueError, match="unknown signal 'speed'"):
        pid_controller("speed")


@pytest.mark.parametrize("factory,kwargs,match", [
    (skyhook, {"c_sky": -1.0}, "c_sky"),
    (skyhook_on_off, {"i_max": 0.0}, "i_max"),
    (skyhook_on_off, {"i_min": 3.0}, "i_min"),
    (hybrid_skyhook_groundhook, {"alpha": 1.5}, "alpha"),
    (sh_add, {"alpha": np.nan}, "alpha"),
    (constant_current, {"current": 2.5}, "current"),
    (lqr_controller, {"mode": "bang"}, "mode"),
])
def test_bad_controller_parameters(factory, kwargs, match):
    with pytest.raises(ValueError, match=match):
        factory(**kwargs)


def test_unknown_controller_name_lists_the_available_ones():
    with pytest.raises(ValueError, match="unknown controller 'skyhok'.*skyhook_on_off"):
        make_controller("skyhok")
    assert make_controller("passive") is None


SHORT_STEP = mrcontrol.step(0.1, 0.2)
SHORT_BUMP = mrcontrol.bump(0.1, 2.0, 10.0, 0.2)
# Roads for the run-everything test: the event early, a short window after it.
EARLY = {"step": mrcontrol.step(0.1, 0.05), "bump": mrcontrol.bump(0.1, 2.0, 10.0, 0.05)}


@pytest.mark.parametrize("road", list(EARLY))
@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_controller_runs_in_the_closed_loop(name, road):
    loop = closed_loop(make_controller(name), damper=mrcontrol.paper.paper_damper())
    # Every law runs in the loop on the default engine (finiteness is checked
    # by simulate itself) ...
    resp = simulate(loop, EARLY[road], 0.4)
    if name == "passive":
        return
    # ... and really commands the damper: the current it asks for is not a
    # constant unless the law is one, and the damper force is not zero.
    command = np.asarray(resp.outputs["i_cmd"])
    if not name.startswith("constant"):
        assert command.max() - command.min() > 0.1
    assert np.abs(resp.outputs["F_MR"]).max() > 10.0


def test_on_off_skyhook_switches_where_its_law_says_in_the_closed_loop():
    resp = simulate(closed_loop(skyhook_on_off()), SHORT_STEP, 0.8)
    v_s, v_rel, command = (resp.outputs[s] for s in ("v_s", "v_rel", "i_cmd"))
    switch = v_s * v_rel
    far = np.abs(switch) > 3e-3            # 3 switching widths (see above)
    np.testing.assert_allclose(command[far], np.where(switch >= 0, 2.0, 0.0)[far],
                               atol=0.0025 * 2.0)
    assert 0 < np.count_nonzero(switch[far] > 0) < far.sum()


def test_constant_current_bounds_of_the_mr_car():
    # More current, more damping: body travel shrinks from 0 A to 2 A.
    soft = simulate(closed_loop(constant_current(0.0)), SHORT_STEP, 0.8)
    hard = simulate(closed_loop(constant_current(2.0)), SHORT_STEP, 0.8)
    assert mrcontrol.rms(hard, "suspension_travel") < mrcontrol.rms(soft, "suspension_travel")
    assert np.all(soft.outputs["i"] == 0.0) and np.all(hard.outputs["i"] == 2.0)


def test_interconnect_never_reports_an_algebraic_loop_with_acceleration_feedback():
    # ADD reads the body acceleration, which has direct feedthrough from the
    # damper force; the sensor filter keeps the loop well posed.
    loop = closed_loop(add_controller())
    assert isinstance(loop, control.InterconnectedSystem)
    assert "sensors" in [s.name for s in loop.syslist]
    assert "sensors_a_s" in loop.state_labels
    resp = simulate(loop, SHORT_BUMP, 0.3)
    # The law reads the filtered body acceleration: it follows the true one
    # (measured: 4 % RMS error, correlation 0.999) and switches the damper on.
    measured = resp.states[list(resp.state_labels).index("sensors_a_s")]
    true = np.asarray(resp.outputs["a_s"])
    assert np.sqrt(np.mean((measured - true) ** 2)) < 0.1 * np.sqrt(np.mean(true ** 2))
    assert np.asarray(resp.outputs["i_cmd"]).max() > 1.0


def test_a_controller_name_builds_the_loop_its_block_does():
    # A registry name goes wherever a controller goes: closed_loop, closed_loops,
    # the paper's loop; the responses equal those of the block itself.
    road = mrcontrol.step(0.1, 0.02)

    def response(loop):
        return simulate(loop, road, 0.1, engine="numpy").outputs

    expected = response(closed_loop(skyhook()))
    for loop in (closed_loop("skyhook"), mrcontrol.loop.closed_loops("skyhook")["skyhook"]):
        np.testing.assert_array_equal(response(loop), expected)
    np.testing.assert_array_equal(response(mrcontrol.paper_closed_loop("skyhook")),
                                  response(mrcontrol.paper_closed_loop(skyhook())))
    assert closed_loop("skyhook").params == closed_loop(skyhook()).params


@pytest.mark.parametrize("build", [
    lambda: closed_loop("skyhok"),
    lambda: mrcontrol.loop.closed_loops(["skyhook", "skyhok"]),
    lambda: mrcontrol.loop.closed_loops({"mine": "skyhok"}),
], ids=["closed_loop", "closed_loops", "closed_loops_dict"])
def test_a_misspelled_controller_name_lists_the_known_ones(build):
    with pytest.raises(ValueError, match="unknown controller 'skyhok'; available controllers "
                                         "are passive, .*, skyhook, .*lqr_dyke"):
        build()


@pytest.mark.parametrize("controller", [skyhook(), add_controller(), None, "skyhook"],
                         ids=["unfiltered", "filtered", "passive", "name"])
@pytest.mark.parametrize("bandwidth, error", [(-1.0, ValueError), (0.0, ValueError),
                                              (np.inf, ValueError), (np.nan, ValueError),
                                              (None, TypeError), ("100", TypeError)])
def test_sensor_bandwidth_is_checked_whatever_the_controller_reads(controller, bandwidth,
                                                                    error):
    # One rule: a bandwidth is finite and > 0 even where no signal is filtered.
    with pytest.raises(error, match="sensor_bandwidth"):
        closed_loop(controller, sensor_bandwidth=bandwidth)
    assert closed_loop(controller, sensor_bandwidth=50.0).input_labels == ["x_r"]


# --- ADD on random roads (docs/controllers.rst, "ADD on random roads") ---

def test_add_is_savaresis_rule_in_this_plants_sign_convention():
    # Savaresi et al. 2005: the damper force on the body is -c v_rel with
    # c = c_max where a_s v_rel > 0, so that it opposes the body acceleration.
    # Here the plant takes -F_MR on the body (a_s falls with F_MR) and the
    # damper's force grows with the current, so c_max is i_max.
    car = mrcontrol.QuarterCarParams()
    x = np.zeros(6)
    a_s = [mrcontrol.model.plant_dynamics(x, [0.0, f], car)[4] for f in (0.0, 100.0)]
    assert a_s[1] - a_s[0] == pytest.approx(-100.0 / car.m_s)
    s = SIGNALS
    hard = _law(add_controller(width=0.0, i_max=1.5, i_min=0.1), **s) == 1.5
    body_force = -np.where(hard, 4000.0, 300.0) * s["v_rel"]     # a viscous two-state damper
    np.testing.assert_array_equal(hard, s["a_s"] * s["v_rel"] > 0)
    assert np.all(body_force[hard] * s["a_s"][hard] < 0)


@pytest.mark.parametrize("factory", [add_controller, sh_add])
def test_default_switching_width_lets_add_switch_on_a_random_road(factory):
    # Regression: a width of 0.5 m^2/s^3 held ADD's current near 1 A on ISO C
    # roads, where |a_s v_rel| is a few 1e-2 m^2/s^3 (signals of that scale
    # here): the law then never switched. The default switches like the exact law.
    rng = np.random.default_rng(5)
    s = {"a_s": rng.normal(scale=1.5, size=400), "v_rel": rng.normal(scale=0.08, size=400),
         "v_s": rng.normal(scale=0.15, size=400)}
    exact = _law(factory(width=0.0), **s)
    default = np.abs(_law(factory(), **s) - exact)
    assert np.mean(default < 0.05) > 0.9
    assert np.mean(np.abs(_law(factory(width=0.5), **s) - exact) < 0.05) < 0.1


@pytest.mark.slow
def test_add_and_the_random_road_designs_beat_the_passive_car_on_iso_c():
    # 20 s of ISO C at 10 m/s, 3 seeds (the table of benchmarks/add_random_roads.py):
    # passive 1.073 m/s^2, the old ADD 1.646, the ADD of today and the iso_c designs ~1.0.
    from mrcontrol.paper import tuned_controller
    loops = {"passive": None, "add": add_controller(),
             "add iso_c": tuned_controller("add", design="iso_c"),
             "sh_add iso_c": tuned_controller("sh_add", design="iso_c")}
    frame = mrcontrol.compare_on_roads(loops, "C", (10,), 20.0, seeds=(0, 1, 2),
                                       metrics=("a_w",))
    mean = frame.groupby("controller")["a_w"].mean()
    assert mean["passive"] == pytest.approx(1.073, abs=2e-3)
    for name in ("add", "add iso_c", "sh_add iso_c"):
        assert mean[name] < 0.95 * mean["passive"], name

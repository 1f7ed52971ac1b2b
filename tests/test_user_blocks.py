"""A user's blocks written with mrcontrol.blocks: keys, renaming, the three engines, gradients."""

import dataclasses
import math

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol.blocks import make_block, namespace, renamed, sample_time, sampled

ROAD = mrcontrol.step(0.05, 0.05)
DURATION = 0.2
POINT = {"controller_c": 2500.0, "sensors_f_c": 30.0}


def soft_skyhook_force(t, x, u, params):
    xp = namespace(x, u)
    on = 0.5 * (1.0 + xp.tanh(u[0] * u[1] / params["width"]))
    return xp.stack([params["c"] * u[0] * on])


def soft_skyhook(c=2500.0, name="soft_skyhook"):
    return make_block(None, soft_skyhook_force, inputs=["v_s", "v_rel"], outputs=["F_desired"],
                      name=name, params={"c": c, "width": 1e-3},
                      param_ranges={"c": {"low": 0.0}, "width": {"low": 0.0, "low_open": True}},
                      feedthrough={"F_desired": ["v_s", "v_rel"]})


def filter_rates(t, x, u, params):
    xp = namespace(x, u)
    w = 2.0 * math.pi * params["f_c"]
    return xp.stack([x[1], w * w * (u[0] - x[0]) - math.sqrt(2.0) * w * x[1]])


def filter_output(t, x, u, params):
    return x[:1]


def velocity_sensor(f_c=30.0):
    return make_block(filter_rates, filter_output, inputs=["v_s"], outputs=["v_s"],
                      states=["v_s", "dv_s"], name="sensors", params={"f_c": f_c},
                      param_ranges={"f_c": {"low": 0.0, "low_open": True}}, feedthrough={})


def user_loop(c=2500.0, f_c=30.0):
    """The closed loop with the user's controller and the user's velocity filter."""
    blocks = dataclasses.replace(mrcontrol.loop.loop_blocks(soft_skyhook(c)),
                                 sensors=velocity_sensor(f_c))
    return control.interconnect(
        blocks.systems(), connections=blocks.connections(), inplist=["plant.x_r"],
        inputs=["x_r"], outlist=["plant.a_p", "plant.suspension_travel", "damper.F_MR"],
        outputs=["a_p", "suspension_travel", "F_MR"], name="user_loop", check_unused=False)


def test_a_user_block_prefixes_its_parameters_by_its_name():
    block = soft_skyhook()
    assert block.params == {"soft_skyhook_c": 2500.0, "soft_skyhook_width": 1e-3}
    info = mrcontrol.blocks.block_info(block)
    assert info.param_ranges == {"soft_skyhook_c": {"low": 0.0},
                                 "soft_skyhook_width": {"low": 0.0, "low_open": True}}
    # The function gets its own parameters by short name, defaults and overrides merged.
    u = np.array([0.2, 0.3])
    assert block.outfcn(0.0, None, u, {"soft_skyhook_c": 1000.0}) == \
        pytest.approx(1000.0 * 0.2 * 0.5 * (1.0 + np.tanh(0.06 / 1e-3)), rel=1e-15)


def test_renamed_re_keys_a_user_block_and_keeps_it_sampled():
    other = renamed(soft_skyhook(c=1800.0), "mine")
    assert other.name == "mine"
    assert other.params == {"mine_c": 1800.0, "mine_width": 1e-3}
    assert set(mrcontrol.blocks.block_info(other).param_ranges) == set(other.params)
    held = renamed(sampled(soft_skyhook(), 2e-3), "controller")
    assert sample_time(held) == 2e-3 and set(held.params) == {"controller_c", "controller_width"}


def test_a_user_controller_answers_to_controller_keys_in_closed_loop():
    loop = mrcontrol.closed_loop(soft_skyhook())
    keys = {k for k in loop.params if not k.startswith("plant_")}
    assert keys == {"controller_c", "controller_width"}
    base = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy")
    soft = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy", params={"controller_c": 800.0})
    built = mrcontrol.simulate(mrcontrol.closed_loop(soft_skyhook(c=800.0)), ROAD, DURATION,
                               engine="numpy")
    # The override is the same computation as a block built with that value.
    np.testing.assert_allclose(soft.outputs, built.outputs, rtol=1e-12, atol=1e-12)
    assert abs(mrcontrol.rms(soft, "a_p") - mrcontrol.rms(base, "a_p")) > 1e-3
    with pytest.raises(ValueError, match="controller_c"):
        mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy", params={"controller_c": -1.0})
    with pytest.raises(ValueError, match="unknown parameter.*'c'"):
        mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy", params={"c": 800.0})


def test_toolbox_blocks_keep_their_keys():
    def controller_keys(block):
        return sorted(k for k in mrcontrol.closed_loop(block).params if not k.startswith("plant"))

    assert controller_keys(mrcontrol.skyhook(name="sky")) == ["controller_c_sky",
                                                              "controller_width"]
    assert controller_keys(mrcontrol.paper.paper_controller()) == [
        "controller_force_scale", "controller_vrel_scale", "controller_vs_scale"]
    fields = mrcontrol.QuarterCarParams().as_dict()
    assert set(mrcontrol.quarter_car(name="car").params) == {f"car_{k}" for k in fields}
    assert mrcontrol.controllers.pid_controller("v_s", 1.0, 0.0, 0.0, name="pid").params == \
        {"pid_kp": 1.0, "pid_ki": 0.0, "pid_kd": 0.0}


def test_make_block_rejects_bad_parameter_declarations():
    with pytest.raises(ValueError, match="param_ranges of block 'x' names unknown.*'k'"):
        make_block(None, filter_output, inputs=["u"], outputs=["y"], name="x",
                   params={"c": 1.0}, param_ranges={"k": {}})
    with pytest.raises(TypeError, match="params must be a dict"):
        make_block(None, filter_output, inputs=["u"], outputs=["y"], name="x", params=[1.0])


@pytest.mark.slow
def test_a_plain_numpy_nlsys_runs_on_python_control_and_numpy():
    def law(t, x, u, params):
        return np.array([params.get("c", 2500.0) * u[0]])

    plain = control.nlsys(None, law, inputs=["v_s"], outputs=["F_desired"], name="plain",
                          params={"c": 2500.0})
    loop = mrcontrol.closed_loop(plain)
    assert "c" in loop.params                     # python-control's keys, as given
    reference = mrcontrol.simulate(loop, ROAD, DURATION, engine="python-control")
    fixed = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy")
    # Adaptive solve_ivp (rtol 1e-6) against fixed-step RK4 at 1 ms: a few 1e-5 of the peak.
    for signal in ("a_p", "suspension_travel"):
        ref = reference.outputs[signal]
        assert np.abs(fixed.outputs[signal] - ref).max() <= 1e-3 * np.abs(ref).max()
    with pytest.raises(ValueError, match="mrcontrol.blocks.make_block"):
        mrcontrol.simulate(loop, ROAD, DURATION, engine="jax")


@pytest.mark.slow
def test_user_blocks_give_the_same_response_on_every_engine():
    loop = user_loop()
    assert {k for k in loop.params if not k.startswith("plant_")} == \
        {"controller_c", "controller_width", "sensors_f_c"}
    reference = mrcontrol.simulate(loop, ROAD, DURATION, engine="python-control")
    fixed = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy")
    # Adaptive solve_ivp (rtol 1e-6) against fixed-step RK4 at 1 ms: about 1e-4 of the peak.
    for signal in ("a_p", "suspension_travel"):
        ref = reference.outputs[signal]
        assert np.abs(fixed.outputs[signal] - ref).max() <= 1e-3 * np.abs(ref).max()
    filtered = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy",
                                  params={"sensors_f_c": 5.0})
    assert abs(mrcontrol.rms(filtered, "a_p") - mrcontrol.rms(fixed, "a_p")) > 1e-3
    pytest.importorskip("jax")
    traced = mrcontrol.simulate(loop, ROAD, DURATION, engine="jax")
    # The same RK4 scheme on the same grid: equal up to rounding.
    np.testing.assert_allclose(traced.outputs, fixed.outputs, rtol=1e-9, atol=1e-9)


@pytest.mark.slow
def test_metric_gradient_differentiates_through_user_blocks():
    pytest.importorskip("jax")
    loop = user_loop()
    value, gradient = mrcontrol.metric_gradient(loop, ROAD, DURATION, metric="rms:a_p",
                                                params=POINT, return_value=True)
    assert set(gradient) == set(POINT)
    assert value == pytest.approx(
        mrcontrol.rms(mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy"), "a_p"), rel=1e-9)
    for key, h in (("controller_c", 10.0), ("sensors_f_c", 0.1)):
        def rms_at(v, key=key):
            response = mrcontrol.simulate(loop, ROAD, DURATION, engine="numpy",
                                          params={**POINT, key: v})
            return mrcontrol.rms(response, "a_p")

        central = (rms_at(POINT[key] + h) - rms_at(POINT[key] - h)) / (2 * h)
        # Central difference: error O(h^2 f''') on a smooth law, far under 1 % here.
        assert gradient[key] == pytest.approx(central, rel=1e-2), key
        assert abs(gradient[key]) > 1e-6

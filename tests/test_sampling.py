"""Sampled blocks: a zero-order hold at a control rate, on the fixed-step engines."""

import numpy as np
import pytest

import mrcontrol
from mrcontrol import closed_loop, rms, sampled, simulate, skyhook

STEP = mrcontrol.step(0.05, 0.1)
DAMPER = mrcontrol.paper.paper_damper()
METRICS = ("a_p", "a_s", "x_p", "seat_travel")


def _loop(sample_time=None):
    return closed_loop(skyhook(2500.0), damper=DAMPER, sample_time=sample_time)


def test_the_command_is_held_between_samples_and_renewed_at_each():
    period = 2e-3
    resp = simulate(_loop(period), STEP, 0.4, engine="numpy", dt=5e-4)
    t, command = resp.time, resp.outputs["F_desired"]
    for k in range(int(0.4 / period)):          # constant on [k T, (k + 1) T)
        inside = (t >= k * period - 1e-12) & (t < (k + 1) * period - 1e-12)
        assert np.ptp(command[inside]) == 0.0, k
    steps = np.flatnonzero(np.diff(command) != 0.0) + 1
    assert steps.size > 20                       # it does change, at sample instants only
    np.testing.assert_allclose(np.round(t[steps] / period) * period, t[steps], atol=1e-12)


def test_a_continuous_block_is_not_held():
    resp = simulate(_loop(), STEP, 0.4, engine="numpy", dt=5e-4)
    t, command = resp.time, resp.outputs["F_desired"]
    steps = np.flatnonzero(np.diff(command) != 0.0) + 1
    off_instants = np.abs(t[steps] / 2e-3 - np.round(t[steps] / 2e-3)) > 1e-6
    assert np.count_nonzero(off_instants) > 50    # it changes between 2 ms instants too


@pytest.mark.parametrize("engine", ["numpy", "jax"])
def test_the_held_block_runs_only_at_its_sample_instants(engine, monkeypatch):
    if engine == "jax":
        pytest.importorskip("jax")
    calls = []
    controller = skyhook(2500.0)
    outfcn = controller.outfcn

    def counting(t, x, u, params):
        calls.append(np.shape(u))
        return outfcn(t, x, u, params)

    if engine == "numpy":
        monkeypatch.setattr(controller, "outfcn", counting)
        loop = closed_loop(controller, damper=DAMPER, sample_time=1e-3)
        simulate(loop, STEP, 0.2, engine="numpy")
        # 200 samples plus the initial one; the recorded outputs read the held
        # value. A continuous controller runs at each of the 4 x 400 RK4 stages.
        assert len(calls) == 201
    else:
        loop = closed_loop(controller, damper=DAMPER, sample_time=1e-3)
        a = simulate(loop, STEP, 0.2, engine="jax")
        b = simulate(loop, STEP, 0.2, engine="numpy")
        for name in METRICS:
            np.testing.assert_allclose(rms(a, name), rms(b, name), rtol=1e-12)


def test_sampled_loop_converges_to_the_continuous_one():
    # The default engine (JAX where installed: one compilation serves every
    # period, which is a runtime argument).
    continuous = simulate(_loop(), STEP, 1.0)
    errors = []
    for period in (4e-3, 2e-3, 1e-3, 5e-4):
        resp = simulate(_loop(period), STEP, 1.0)
        errors.append(max(abs(rms(resp, m) / rms(continuous, m) - 1) for m in METRICS))
    # A hold delays the command by T/2 on average: the error falls at least as
    # fast as first order in T (halving T at least halves it, within 20 %).
    assert all(a > 1.6 * b for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 5e-3


def test_closed_loop_samples_the_ecu_blocks_only():
    loop = closed_loop(skyhook(2500.0), damper=DAMPER, sample_time=1e-3,
                       failsafe=mrcontrol.failsafe())
    assert mrcontrol.engine.sampled_blocks(loop) == {"controller": 1e-3, "inverse": 1e-3,
                                              "failsafe": 1e-3}
    assert mrcontrol.engine.sampled_blocks(_loop()) == {}


def test_python_control_refuses_a_sampled_loop():
    with pytest.raises(ValueError, match="sampled block.*'controller'.*numpy"):
        simulate(_loop(1e-3), STEP, 0.1, engine="python-control")
    with pytest.raises(ValueError, match="python-control"):
        simulate(_loop(1e-3), STEP, 0.1, solve_ivp_kwargs={"rtol": 1e-6})


@pytest.mark.parametrize("bad, error", [(0.0, ValueError), (-1e-3, ValueError),
                                        (2.0, ValueError), ("1e-3", TypeError),
                                        (True, TypeError), (float("nan"), ValueError)])
def test_bad_sample_times_are_refused(bad, error):
    with pytest.raises(error, match="sample_time"):
        sampled(skyhook(), bad)
    with pytest.raises(error, match="sample_time"):
        closed_loop(skyhook(), sample_time=bad)


def test_sampled_refuses_an_interconnect_and_a_non_block():
    with pytest.raises(TypeError, match="interconnect"):
        sampled(_loop(), 1e-3)
    with pytest.raises(TypeError, match="block"):
        sampled("skyhook", 1e-3)


def test_sampling_does_not_change_the_original_block():
    controller = skyhook(2500.0)
    held = sampled(controller, 1e-3)
    assert mrcontrol.blocks.sample_time(held) == 1e-3
    assert mrcontrol.blocks.sample_time(controller) is None
    assert held.name == controller.name and held.params == controller.params


def test_a_sample_time_off_the_integration_grid_is_still_exact():
    # 0.7 ms does not divide the 1 ms step: its instants cut the steps, so
    # the coarse run agrees with a fine one (0.1 ms, on the instants) to the
    # RK4 error (measured 7.9e-6), far below the effect of a 7 % longer period
    # (0.75 ms: 2.7e-3), which is what a hold renewed at the next step would be.
    loop = closed_loop(skyhook(2500.0), damper=DAMPER, sample_time=7e-4)
    coarse = simulate(loop, STEP, 0.3)
    fine = simulate(loop, STEP, 0.3, step=1e-4)
    for name in METRICS:
        assert rms(coarse, name) == pytest.approx(rms(fine, name), rel=1e-4), name


def test_a_renamed_sampled_controller_stays_sampled():
    loop = closed_loop(sampled(skyhook(2500.0, name="sky"), 2e-3), damper=DAMPER)
    assert mrcontrol.engine.sampled_blocks(loop) == {"controller": 2e-3}


def _identity(name):
    from mrcontrol.blocks import make_block, namespace

    def outfcn(t, x, u, params):
        return namespace(x, u).stack([u[0]])

    return make_block(None, outfcn, inputs=["u"], outputs=["y"], name=name,
                      feedthrough={"y": ("u",)})


@pytest.mark.parametrize("engine", ["numpy", "jax"])
def test_a_block_sampled_faster_reads_the_held_value_of_a_slower_one(engine):
    if engine == "jax":
        pytest.importorskip("jax")
    import control

    slow, fast = sampled(_identity("slow"), 3e-3), sampled(_identity("fast"), 1e-3)
    system = control.interconnect([slow, fast], connections=[["fast.u", "slow.y"]],
                                  inplist=["slow.u"], inputs=["x_r"],
                                  outlist=["slow.y", "fast.y"], outputs=["y_slow", "y_fast"])
    resp = simulate(system, lambda t: t, 0.012, engine=engine, dt=5e-4)
    t = resp.time
    expected = np.floor(t / 3e-3 + 1e-9) * 3e-3          # a 3 ms staircase of the ramp
    np.testing.assert_allclose(resp.outputs["y_slow"], expected, atol=1e-12)
    np.testing.assert_allclose(resp.outputs["y_fast"], expected, atol=1e-12)


def test_a_stateless_system_keeps_its_batch_size_on_jax():
    pytest.importorskip("jax")
    import control

    gain = control.ss([], [], [], [[2.0]], inputs=["x_r"], outputs=["y"])
    batch = mrcontrol.simulate_batch(gain, STEP, 0.01, engine="jax", n=40)
    reference = mrcontrol.simulate_batch(gain, STEP, 0.01, engine="numpy", n=40)
    assert batch.outputs.shape == reference.outputs.shape == (1, 40, 11)
    np.testing.assert_allclose(batch.outputs, reference.outputs)

"""How the engines' results become a response: joined chunks, no copies, non-finite values."""

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol.engine import prepare as prep

LOOP = mrcontrol.closed_loop(mrcontrol.skyhook(4000.0), damper=mrcontrol.paper.paper_damper())
ROAD = mrcontrol.step(0.05, 0.02)
GAINS = np.linspace(1000.0, 5000.0, 5)


def _run(spec):
    from mrcontrol.engine.backends import run_numpy

    return prep.run_problem(spec, run_numpy)


def test_chunks_are_joined_in_scenario_order(monkeypatch):
    spec = prep.prepare(LOOP, ROAD, 0.1, params={"controller_c_sky": GAINS},
                        outputs=["a_p", "x_p"], return_x=True, engine="numpy")
    y_one, x_one = _run(spec)
    # three chunks of two scenarios, the last padded with a copy of scenario 4
    monkeypatch.setattr(prep, "_chunks", lambda *args: ([(0, 2), (2, 4), (4, 5)], 2))
    y, x = _run(spec)
    assert y.shape == y_one.shape == (2, 5, 101) and x.shape == x_one.shape
    # the same arithmetic per scenario on other batch widths: equal to rounding
    np.testing.assert_allclose(y, y_one, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, x_one, rtol=1e-12, atol=1e-15)


def test_a_single_chunk_is_not_copied():
    spec = prep.prepare(LOOP, ROAD, 0.05, params={"controller_c_sky": GAINS},
                        outputs=["a_p"], return_x=True, engine="numpy")
    result = (np.zeros((1, 5, 51)), np.zeros((LOOP.nstates, 5, 51)))
    y, x = prep.run_problem(spec, lambda problem: result)
    assert y is result[0] and x is result[1]
    # a read-only result (JAX's are views of its buffers) is copied
    frozen = tuple(np.array(a) for a in result)
    for a in frozen:
        a.flags.writeable = False
    y, x = prep.run_problem(spec, lambda problem: frozen)
    assert y.flags.writeable and x.flags.writeable
    assert not np.shares_memory(y, frozen[0]) and not np.shares_memory(x, frozen[1])


def test_a_response_holds_the_engine_result_itself():
    batch = mrcontrol.simulate_batch(LOOP, ROAD, 0.1, engine="numpy",
                                     params={"controller_c_sky": GAINS},
                                     outputs=["a_p", "x_p"], return_states=True)
    assert isinstance(batch, control.TimeResponseData)
    assert batch.y.shape == (2, 5, 101) and batch.x.shape == (LOOP.nstates, 5, 101)
    assert batch.time.shape == (101,) and batch.ntraces == 5 and batch.noutputs == 2
    assert batch.outputs["x_p"].shape == (5, 101)
    assert batch.y.flags.writeable and batch.x.flags.writeable
    # the chosen outputs are the loop's rows of those names, scenario by scenario
    every = mrcontrol.simulate_batch(LOOP, ROAD, 0.1, engine="numpy",
                                     params={"controller_c_sky": GAINS}, return_states=True)
    assert every.noutputs == LOOP.noutputs
    for name in ("a_p", "x_p"):
        np.testing.assert_array_equal(batch.outputs[name], every.outputs[name])
    np.testing.assert_array_equal(batch.x, every.x)
    assert np.ptp(batch.outputs["a_p"][:, -1]) > 0      # the gains act: traces differ
    single = mrcontrol.simulate(LOOP, ROAD, 0.1, engine="numpy")      # c_sky = 4000
    assert single.y.shape == (LOOP.noutputs, 101) and single.u.shape == (1, 101)
    assert single.states.shape == (LOOP.nstates, 101)
    np.testing.assert_allclose(single.outputs["x_p"], batch.outputs["x_p"][3], rtol=1e-12,
                               atol=1e-15)


def test_jax_results_are_writable():
    pytest.importorskip("jax")
    batch = mrcontrol.simulate_batch(LOOP, ROAD, 0.05, engine="jax",
                                     params={"controller_c_sky": GAINS}, outputs=["a_p"])
    assert batch.y.flags.writeable


def _blowing_up(after, value):
    def outfcn(t, x, u, params):                # `value` from `after` on, where the road is up
        return np.where((t >= after) & (u != 0.0), value, u)
    return control.nlsys(None, outfcn, inputs=["x_r"], outputs=["y"], name="user")


def test_a_non_finite_output_is_named_with_its_time_and_scenario():
    with pytest.raises(ValueError, match=r"'user' diverged: output\(s\) 'y' not finite "
                                         r"at t = 0.05 s.*'numpy'"):
        mrcontrol.simulate(_blowing_up(0.05, np.inf), ROAD, 0.1, engine="numpy")
    roads = [mrcontrol.step(0.0, 0.0), ROAD]          # scenario 0 stays on the ground
    with pytest.raises(ValueError, match="in scenario 1: output.*t = 0.03 s"):
        mrcontrol.simulate_batch(_blowing_up(0.03, np.nan), roads, 0.1, engine="numpy")


def test_values_whose_sum_overflows_are_finite():
    # 1e308 on 81 samples: their sum is inf, every value finite
    response = mrcontrol.simulate(_blowing_up(0.0, 1e308), ROAD, 0.1, engine="numpy")
    assert np.isinf(np.sum(response.y)) and np.isfinite(response.y).all()


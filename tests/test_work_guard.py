"""Refused before it runs: too much work, solver options scipy takes badly; the step check.

A simulation whose steps x scenarios x states or whose step grid exceeds its
limit is refused at once, on every engine, with the cost in the message; the
python-control engine's solver options are checked by key, range and method;
:func:`mrcontrol.engine.step_convergence` tells a smooth loop from one that
chatters.
"""

import time

import numpy as np
import pytest

import mrcontrol
from mrcontrol import config
from mrcontrol.damper import AccelerationBranch
from mrcontrol.engine import check_work, step_convergence

CAR, ROAD = mrcontrol.quarter_car(), mrcontrol.step(0.02, 0.02)


@pytest.fixture(autouse=True)
def _defaults():
    yield
    config.reset_defaults()


def _refused(call, *fragments):
    start = time.perf_counter()
    with pytest.raises(ValueError) as info:
        call()
    assert time.perf_counter() - start < 1.0         # refused, not attempted
    for fragment in fragments:
        assert fragment in str(info.value), info.value
    return str(info.value)


@pytest.mark.parametrize("engine", ["numpy", "jax"])
def test_a_tiny_step_is_refused_before_anything_is_allocated(engine):
    if engine not in mrcontrol.engine.available_engines():
        pytest.skip("JAX is not installed")
    # 0.5 s at 1e-12 s: 5e11 steps (the grid alone would be 3.6 TiB and more)
    message = _refused(lambda: mrcontrol.simulate(CAR, ROAD, 0.5, dt=0.5, step=1e-12,
                                                  engine=engine),
                       "500,000,000,000 integration step(s)", "x 6 state(s)",
                       "engine.max_work", "set_defaults('engine', max_work=")
    assert message.startswith("simulate would take")
    _refused(lambda: mrcontrol.simulate_batch(CAR, ROAD, 0.5, dt=0.5, step=1e-12,
                                              engine=engine, n=3),
             "simulate_batch would take", "x 3 scenario(s)")


def test_the_step_grid_memory_is_bounded_too():
    config.set_defaults("engine", max_work=1e20)
    _refused(lambda: mrcontrol.simulate(CAR, ROAD, 0.5, dt=0.5, step=1e-9, engine="numpy"),
             "48.4 GiB for its step grid", "engine.max_result_bytes")


def test_many_scenarios_count_in_the_work():
    config.set_defaults("engine", max_work=1e6)
    # 100 steps x 2000 scenarios x 6 states = 1.2e6
    _refused(lambda: mrcontrol.simulate_batch(CAR, ROAD, 0.1, n=2000, engine="numpy",
                                              outputs=["a_p"]),
             "100 integration step(s) x 2,000 scenario(s) x 6 state(s) = 1.2e+06")
    resp = mrcontrol.simulate_batch(CAR, ROAD, 0.1, n=1000, engine="numpy", outputs=["a_p"])
    assert np.shape(resp.outputs) == (1, 1000, 101)


def test_the_python_control_engine_with_a_tiny_max_step_is_refused():
    _refused(lambda: mrcontrol.simulate(CAR, ROAD, 0.05, solve_ivp_kwargs={"max_step": 1e-12}),
             "simulate (engine 'python-control') would take", "max_step")


def test_check_work_is_public_and_checks_its_own_arguments():
    assert check_work(4000, 100, 6) == 2.4e6
    assert check_work(10, 1, 0) == 10.0                  # no states counts as one
    config.set_defaults("engine", max_work=1e3)
    _refused(lambda: check_work(1001, caller="frequency_response", hint="fewer frequencies"),
             "frequency_response would take 1,001 integration step(s)", "fewer frequencies")
    for bad in (-1, float("nan"), "10", True):
        with pytest.raises(ValueError, match="steps must be a finite number >= 0"):
            check_work(bad)
    with pytest.raises(ValueError, match="max_work must be a finite number > 0"):
        config.set_defaults("engine", max_work=0)


NAN = float("nan")
# (solve_ivp_kwargs, a fragment of the error)
BAD_OPTIONS = {
    "NaN atol": ({"atol": NAN}, "solve_ivp_kwargs['atol'] must be finite"),
    "NaN rtol": ({"rtol": NAN}, "solve_ivp_kwargs['rtol'] must be finite"),
    "zero atol": ({"atol": 0.0}, "solve_ivp_kwargs['atol'] must be > 0"),
    "rtol below scipy's floor": ({"rtol": 1e-20}, "must be >= 2.22e-14"),
    "misspelt key": ({"rtoll": 1e-3}, "unknown option(s) 'rtoll'; the python-control engine "
                     "takes method, rtol, atol, first_step, max_step"),
    "atol of the wrong length": ({"atol": [1e-9] * 5}, "one value per state (6 values)"),
    "unknown method": ({"method": "RK99"}, "'RK45', 'DOP853', 'Radau', 'BDF', 'LSODA'"),
    "zero max_step": ({"max_step": 0.0}, "solve_ivp_kwargs['max_step'] must be > 0"),
    "infinite first_step": ({"first_step": np.inf}, "solve_ivp_kwargs['first_step']"),
}


@pytest.mark.parametrize("case", sorted(BAD_OPTIONS))
def test_bad_solver_options_are_refused_at_the_front_door(case):
    options, fragment = BAD_OPTIONS[case]
    _refused(lambda: mrcontrol.simulate(CAR, ROAD, 0.05, solve_ivp_kwargs=options), fragment)


def test_good_solver_options_pass_through():
    from scipy.integrate import Radau

    base = mrcontrol.simulate(CAR, ROAD, 0.05, solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12})
    per_state = mrcontrol.simulate(CAR, ROAD, 0.05, solve_ivp_method=Radau,
                                   solve_ivp_kwargs={"rtol": 1e-9, "atol": [1e-12] * 6})
    np.testing.assert_allclose(per_state.outputs, base.outputs, rtol=1e-5, atol=1e-7)
    with pytest.raises(TypeError, match="solve_ivp_method must be the name"):
        mrcontrol.simulate(CAR, ROAD, 0.05, solve_ivp_method=42)


def test_step_convergence_passes_a_smooth_loop():
    check = step_convergence(CAR, ROAD, 0.1)
    assert check.converged and check.flagged == () and check.step == 1e-3
    assert check.engine == "numpy" and check.outputs == tuple(CAR.output_labels)
    # RK4 on the linear car: the halving moves every output by about 1e-6 of its size
    assert max(check.relative.values()) < 1e-4
    assert all(check.rms_difference[s] <= check.max_difference[s] for s in check.outputs)
    only = step_convergence(CAR, ROAD, 0.1, outputs=["a_p"], step=5e-4)
    assert only.outputs == ("a_p",) and only.step == 5e-4


def test_step_convergence_flags_a_chattering_loop():
    # The Choi damper with a sharp branch switch chatters near rest (docs/damper.rst):
    # the force jumps by kN between the two runs while its RMS moves by a few newtons.
    car = mrcontrol.mr_quarter_car(
        damper=mrcontrol.damper.mr_damper(branch=AccelerationBranch(tau=1e-3)))
    check = step_convergence(car, ROAD, 0.1, inputs={"i_cmd": 2.0}, outputs=["F_MR", "x_p"])
    assert not check.converged and "F_MR" in check.flagged
    assert check.max_difference["F_MR"] > 500.0               # N (measured: kN)
    assert check.rms_difference["F_MR"] < 0.1 * check.max_difference["F_MR"]


def test_step_convergence_checks_its_arguments():
    with pytest.raises(ValueError, match="engine must be 'numpy' or 'jax'"):
        step_convergence(CAR, ROAD, 0.1, engine="python-control")
    with pytest.raises(ValueError, match="rtol must be > 0"):
        step_convergence(CAR, ROAD, 0.1, rtol=0.0)
    with pytest.raises(ValueError, match="outputs"):
        step_convergence(CAR, ROAD, 0.1, outputs=["nope"])


def test_a_study_checks_its_whole_work_before_it_runs(monkeypatch):
    from mrcontrol.studies import plan

    def never(*args, **kwargs):
        raise AssertionError("a chunk ran")

    monkeypatch.setattr(plan, "run_chunk", never)
    with pytest.raises(ValueError, match=r"study would take .* 1,000,000 scenario"):
        mrcontrol.study(["passive"], "C", speeds=[10.0], seeds=10**6, duration=1000.0,
                        engine="numpy")

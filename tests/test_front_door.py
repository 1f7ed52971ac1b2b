"""One front door: every engine of :func:`mrcontrol.simulate` runs from the same prepared problem.

The same bad input gives the same error on the python-control, numpy and
JAX engines; every response records its engine and parameters; the
breakpoints a block declares (a fault's start) cut the integration of every
engine; and the python-control engine gives the values it gave before it ran
from the prepared problem.
"""

import numpy as np
import pytest

import mrcontrol
from mrcontrol.engine import reference
from mrcontrol.engine.prepare import prepare
from mrcontrol.loop import faults

ENGINES = ["python-control", "numpy", "jax"]


def _engine(engine):
    if engine == "jax":
        pytest.importorskip("jax")
    return engine


def _nan_road(t):
    return np.full(np.shape(t), np.nan)


# (keyword arguments of simulate, error type, a fragment of its message)
BAD_INPUT = {
    "unknown param key": ({"params": {"plant_mass": 300.0}}, ValueError,
                          "unknown parameter(s) 'plant_mass'"),
    "param out of range": ({"params": {"plant_m_s": -1.0}}, ValueError, "plant_m_s"),
    "array param": ({"params": {"plant_m_s": [300.0, 400.0]}}, ValueError,
                    "params['plant_m_s'] holds 2 values"),
    "2-D array param": ({"params": {"plant_m_s": [[300.0]]}}, ValueError, "plant_m_s"),
    "x0 of the wrong shape": ({"x0": [0.0] * 5}, ValueError, "x0 must have shape (6,)"),
    "x0 not finite": ({"x0": [np.nan] * 6}, ValueError, "x0"),
    "non-finite road": ({"road": _nan_road}, ValueError,
                        "input 'x_r' returned a non-finite value (nan) at t = 0 s"),
    "list of roads": ({"road": [mrcontrol.step(), mrcontrol.step()]}, TypeError,
                      "use mrcontrol.simulate_batch"),
    "array input": ({"inputs": {"F_MR": np.array([1.0, 2.0])}}, TypeError,
                    "inputs['F_MR'] must be one number or one road"),
    "list of input roads": ({"inputs": {"F_MR": [mrcontrol.step(), mrcontrol.step()]}},
                            TypeError, "use mrcontrol.simulate_batch"),
    "unknown input": ({"inputs": {"i_cmd": 1.0}}, ValueError, "no input 'i_cmd'"),
    "dt above duration": ({"dt": 2.0}, ValueError, "dt must be <= duration"),
    "inputs as a list": ({"inputs": ["i_cmd", 1.0]}, TypeError,
                         "inputs must be a dict {input name: number or road}, got list"),
}


@pytest.mark.parametrize("params", [{"plant_m_s": 1e-300}, {"plant_c_s": 1e308}],
                         ids=["tiny mass", "huge damping"])
def test_a_diverging_response_is_the_same_error_on_every_engine(params):
    # valid but extreme parameters: the states overflow within a step of the road's
    # step; python-control's solver gives up (it used to be a RuntimeError), the
    # fixed-step engines' outputs are not finite, and no engine warns on the way
    for engine in ENGINES:
        if engine == "jax" and "jax" not in mrcontrol.engine.available_engines():
            continue
        with pytest.raises(ValueError, match=r"the response of 'plant' diverged") as info:
            mrcontrol.simulate(mrcontrol.quarter_car(), mrcontrol.step(0.02, 0.02), 0.05,
                               engine=engine, params=params)
        assert f"(simulated with engine {engine!r})" in str(info.value)
        assert "t = 0.02" in str(info.value)


def _error(engine, kwargs):
    kwargs = dict(kwargs)
    road = kwargs.pop("road", mrcontrol.step(0.1, 0.2))
    with pytest.raises(Exception) as info:
        mrcontrol.simulate(mrcontrol.quarter_car(), road, 0.5, engine=engine, **kwargs)
    return info


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_the_same_bad_input_gives_the_same_error_on_every_engine(case):
    kwargs, kind, fragment = BAD_INPUT[case]
    messages = set()
    for engine in ENGINES:
        if engine == "jax" and "jax" not in mrcontrol.engine.available_engines():
            continue
        info = _error(engine, kwargs)
        assert info.type is kind, (engine, info.value)
        assert fragment in str(info.value), (engine, info.value)
        messages.add(str(info.value))
    assert len(messages) == 1, messages


def test_an_array_parameter_names_itself_and_points_to_simulate_batch():
    loop = mrcontrol.closed_loop(mrcontrol.skyhook())
    with pytest.raises(ValueError, match=r"params\['plant_m_s'\].*mrcontrol\.simulate_batch"):
        mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0, engine="numpy",
                           params={"plant_m_s": [300.0, 400.0]})


@pytest.mark.parametrize("engine", ENGINES)
def test_a_one_value_array_counts_as_its_value(engine):
    car, road = mrcontrol.quarter_car(), mrcontrol.step(0.1, 0.2)
    engine = _engine(engine)
    one = mrcontrol.simulate(car, road, 0.5, engine=engine, params={"plant_m_s": [300.0]})
    scalar = mrcontrol.simulate(car, road, 0.5, engine=engine, params={"plant_m_s": 300.0})
    np.testing.assert_array_equal(one.outputs, scalar.outputs)
    assert one.params == {"plant_m_s": 300.0}


@pytest.mark.parametrize("engine", ENGINES)
def test_every_response_records_its_engine_and_parameters(engine):
    engine = _engine(engine)
    resp = mrcontrol.simulate(mrcontrol.quarter_car(), mrcontrol.step(0.1, 0.2), 0.5,
                              engine=engine, params={"plant_c_s": 1500})
    assert resp.engine == engine
    assert resp.params == {"plant_c_s": 1500.0}
    assert resp.time.shape == (501,) and resp.outputs["x_p"].shape == (501,)
    np.testing.assert_array_equal(resp.inputs["x_r"], np.where(resp.time >= 0.2, 0.1, 0.0))


def test_solver_options_and_step_belong_to_their_engines():
    car, road = mrcontrol.quarter_car(), mrcontrol.step(0.1, 0.2)
    resp = mrcontrol.simulate(car, road, 0.3, solve_ivp_kwargs={"rtol": 1e-8})
    assert resp.engine == "python-control"      # solver options imply it
    with pytest.raises(ValueError, match="python-control engine only"):
        mrcontrol.simulate(car, road, 0.3, engine="numpy", solve_ivp_method="LSODA")
    with pytest.raises(ValueError, match="step applies to the fixed-step engines"):
        mrcontrol.simulate(car, road, 0.3, engine="python-control", step=1e-4)
    with pytest.raises(TypeError, match="solve_ivp_kwargs must be a dict"):
        mrcontrol.simulate(car, road, 0.3, solve_ivp_kwargs=[("rtol", 1e-8)])


# A driver stuck at its largest current from inside an output interval
# (dt = 1 ms): the current jumps at 50.5 ms, not at a sample.
T_STUCK = 0.0505


def _stuck_loop():
    return mrcontrol.closed_loop(mrcontrol.skyhook(), damper=mrcontrol.paper.paper_damper(),
                                 faults=[faults.driver_stuck(2.0, t_start=T_STUCK)])


def test_a_fault_start_is_a_breakpoint_of_the_prepared_problem():
    loop, road = _stuck_loop(), mrcontrol.step(0.05, 0.02)
    for engine in ("numpy", "python-control"):
        spec = prepare(loop, road, 0.1, engine=engine, single=True)
        assert spec["breakpoints"] == (0.02, T_STUCK)
        # the fixed-step grid: a sub-step ends exactly at the fault's start
        assert np.any(spec["grid"].ends == T_STUCK)
        # the python-control engine: a piece ends and the next starts there
        edges = reference.pieces(spec)
        assert (0.02, T_STUCK) in edges and any(start == T_STUCK for start, _ in edges)


def test_the_python_control_engine_cuts_its_integration_at_a_fault_start(monkeypatch):
    calls, solve = [], reference.control.input_output_response

    def spy(system, t_in, *args, **kwargs):
        calls.append((float(t_in[0]), float(t_in[-1])))
        return solve(system, t_in, *args, **kwargs)

    monkeypatch.setattr(reference.control, "input_output_response", spy)
    loop, road = _stuck_loop(), mrcontrol.step(0.05, 0.02)
    resp = mrcontrol.simulate(loop, road, 0.1, engine="python-control")
    # one solver call per smooth piece: cut at the road's step and the fault's start
    assert calls == [(0.0, 0.02), (0.02, T_STUCK), (T_STUCK, 0.1)]
    current = resp.outputs["i"]
    np.testing.assert_array_equal(current[resp.time > T_STUCK], 2.0)
    assert np.all(current[resp.time < T_STUCK] < 2.0)


# The python-control engine's Table-3 signals on the paper's loop, by the
# implementation before it ran from the prepared problem. Rounding differs from
# one machine (and BLAS/SIMD path) to another and moves RK45's adaptive steps:
# the spread seen between machines is 4e-7 relative, within the solver's rtol
# of 1e-6, so the check is at 1e-5 (a missed breakpoint or another solver
# setting moves these values by far more).
PAPER_RMS = {"a_p": 2.785420714021533, "a_s": 2.616287196425267, "x_p": 0.09579130158953204}
# The car alone with a bump, a second input, x0 and a parameter, solved tightly
# (rtol 1e-11, atol 1e-14): machine rounding moves these by about 1e-9.
CAR_KWARGS = {"engine": "python-control", "params": {"plant_m_s": 320},
              "inputs": {"F_MR": mrcontrol.step(50.0, 0.2)},
              "x0": [0.0, 0.0, 0.0, 0.01, 0.0, 0.0]}
CAR_RMS = {"a_p": 1.3035269886258753, "a_s": 1.997624028888613, "x_p": 0.006409354865578841}


def test_the_python_control_engine_is_unchanged_on_the_car():
    road = mrcontrol.bump(0.05, 0.5, 10.0, 0.3)
    tight = mrcontrol.simulate(mrcontrol.quarter_car(), road, 1.5, **CAR_KWARGS,
                               solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-14})
    default = mrcontrol.simulate(mrcontrol.quarter_car(), road, 1.5, **CAR_KWARGS)
    for signal, value in CAR_RMS.items():
        # the problem itself (pieces, inputs, x0, parameters) is unchanged ...
        assert mrcontrol.rms(tight, signal) == pytest.approx(value, rel=1e-7), signal
        # ... and the default solver settings solve it to their tolerance (1e-5 seen)
        assert mrcontrol.rms(default, signal) == pytest.approx(value, rel=1e-4), signal


@pytest.mark.slow
def test_the_python_control_engine_is_unchanged_on_the_paper_loop():
    resp = mrcontrol.simulate(mrcontrol.paper_closed_loop(), mrcontrol.paper_step(), 4.0,
                              engine="python-control")
    for signal, value in PAPER_RMS.items():
        assert mrcontrol.rms(resp, signal) == pytest.approx(value, rel=1e-5), signal

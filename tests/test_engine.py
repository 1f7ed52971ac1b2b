"""The engines: one evaluation of any interconnect, on python-control, numpy and JAX."""

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import closed_loop, rms, simulate, simulate_batch, skyhook
from mrcontrol.blocks import make_block, namespace
from mrcontrol.engine import AlgebraicLoopError, available_engines, system_graph
from mrcontrol.engine.backends import _COMPILED

# The engines that integrate on a fixed step here (JAX only where installed).
FIXED_STEP = [e for e in available_engines() if e != "python-control"]

STEP = mrcontrol.step(0.05, 0.1)
# A step between two grid points (1 ms steps): the grid must be cut there.
OFF_GRID = mrcontrol.step(0.05, 0.10013)
DAMPER = mrcontrol.paper.paper_damper()


def _reference(system, road, duration, **kwargs):
    return simulate(system, road, duration, engine="python-control",
                    solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10}, **kwargs)


def _close(response, reference, names, rel):
    for name in names:
        scale = np.abs(reference.outputs[name]).max()
        error = np.abs(response.outputs[name] - reference.outputs[name]).max()
        assert error <= rel * scale, (name, error, scale)


def _my_controller(name="my_controller"):
    """A user's controller written for any array namespace: a clipped skyhook."""
    def outfcn(t, x, u, params):
        xp = namespace(x, u)
        gain = params.get(f"{name}_gain", 2500.0)
        return xp.stack([gain * xp.where(u[0] * u[1] > 0, u[0], 0.0)])

    return make_block(None, outfcn, inputs=["v_s", "v_rel"], outputs=["F_desired"],
                      name=name, params={f"{name}_gain": 2500.0},
                      feedthrough={"F_desired": ("v_s", "v_rel")}, key=("my_controller",))


def _user_wired():
    """Plant, the user's controller, inverse, driver and damper wired by hand."""
    branch = mrcontrol.damper.loop_branch(DAMPER)
    blocks = [mrcontrol.quarter_car(), _my_controller(),
              mrcontrol.damper.damper_inverse(DAMPER, branch=branch),
              mrcontrol.damper.current_driver(), mrcontrol.damper.mr_damper(DAMPER, branch=branch)]
    return control.interconnect(
        blocks, connections=[
            ["my_controller.v_s", "plant.v_s"], ["my_controller.v_rel", "plant.v_rel"],
            ["inverse.F_desired", "my_controller.F_desired"], ["inverse.v_rel", "plant.v_rel"],
            ["driver.i_cmd", "inverse.i_cmd"], ["damper.i", "driver.i"],
            ["damper.v_rel", "plant.v_rel"], ["plant.F_MR", "damper.F_MR"]],
        inplist=["plant.x_r"], inputs=["x_r"],
        outlist=["plant.a_p", "plant.x_p", "plant.suspension_travel", "damper.F_MR"],
        outputs=["a_p", "x_p", "suspension_travel", "F_MR"], name="user_loop")


@pytest.mark.slow
def test_a_user_wired_interconnect_runs_the_same_on_every_engine():
    system = _user_wired()
    reference = _reference(system, OFF_GRID, 0.25)        # 0.15 s after the step
    runs = {}
    for engine in FIXED_STEP:
        response = runs[engine] = simulate(system, OFF_GRID, 0.25, engine=engine)
        assert response.engine == engine
        # RK4 at 1 ms (error ~h^4) against RK45 at rtol 1e-8 (measured:
        # displacements 1.5e-4 of their peak, RMS of a_p 1.1e-4, of F_MR
        # 7.6e-4). Displacements agree pointwise; the damper force switches
        # branch within a fraction of a step, so its samples near a switch
        # differ by a time shift, and the accuracy stated for it is the
        # metric's (RMS within 0.5 %).
        _close(response, reference, ["x_p", "suspension_travel"], 2e-3)
        for name in ("a_p", "F_MR"):
            assert rms(response, name) == pytest.approx(rms(reference, name), rel=5e-3)
    if "jax" in runs:
        # The same arithmetic in two namespaces: equal to rounding.
        np.testing.assert_allclose(runs["numpy"].outputs, runs["jax"].outputs, rtol=1e-9,
                                   atol=1e-9)


def test_the_engine_reads_the_schedule_from_feedthrough():
    graph = system_graph(closed_loop(skyhook(), damper=DAMPER))
    names = [graph.leaves[b].name for b, _ in graph.schedule]
    # The plant is called twice: state outputs first, accelerations last.
    assert names[0] == "plant" and names[-1] == "plant"
    assert names.index("controller") < names.index("inverse") < names.index("driver") \
        < names.index("damper")


def test_an_algebraic_loop_names_its_blocks():
    a = control.nlsys(None, lambda t, x, u, p: u, inputs=["u"], outputs=["y"], name="alpha")
    b = control.nlsys(None, lambda t, x, u, p: u, inputs=["y"], outputs=["u"], name="beta")
    plant = mrcontrol.quarter_car()
    loop = control.interconnect([plant, a, b], connections=[["alpha.u", "beta.u"],
                                                             ["beta.y", "alpha.y"]],
                                inplist=["plant.x_r", "plant.F_MR"], outlist=["plant.a_p"])
    with pytest.raises(AlgebraicLoopError, match="'alpha', 'beta'"):
        simulate(loop, STEP, 0.1, engine="numpy")


@pytest.mark.slow
def test_batch_columns_equal_single_runs_with_per_scenario_plant_parameters():
    loop = closed_loop(skyhook(), damper=DAMPER)
    masses = np.array([300.0, 350.0, 500.0])
    gains = np.array([1000.0, 3000.0, 6000.0])
    for engine in FIXED_STEP:
        batch = simulate_batch(loop, STEP, 0.3, engine=engine,
                               params={"plant_m_s": masses, "controller_c_sky": gains})
        assert batch.ntraces == 3 and batch.outputs.shape[1] == 3
        values = rms(batch, "a_p")
        for k in range(3):
            single = simulate(loop, STEP, 0.3, engine=engine,
                              params={"plant_m_s": masses[k], "controller_c_sky": gains[k]})
            np.testing.assert_allclose(batch.outputs[:, k], single.outputs, rtol=1e-10,
                                       atol=1e-10)
            assert values[k] == pytest.approx(rms(single, "a_p"), rel=1e-10)


@pytest.mark.jax
def test_a_batch_of_different_roads_matches_single_runs():
    loop = closed_loop(skyhook(), damper=DAMPER)
    roads = [mrcontrol.step(0.05, 0.1), mrcontrol.bump(0.05, 1.0, 10.0, 0.05)]
    batch = simulate_batch(loop, roads, 0.3, engine="jax", outputs=["a_p", "x_p"])
    assert batch.output_labels == ["a_p", "x_p"]
    for k, road in enumerate(roads):
        single = simulate(loop, road, 0.3, engine="jax")
        np.testing.assert_allclose(batch.outputs[0, k], single.outputs["a_p"], rtol=1e-9,
                                   atol=1e-9)
    # A road with a breakpoint between grid points cuts the steps of the whole
    # batch there; the other scenarios then differ only by RK4's own error.
    mixed = simulate_batch(loop, [*roads, OFF_GRID], 0.3, engine="jax", outputs=["a_p"])
    single = simulate(loop, roads[0], 0.3, engine="jax")
    scale = np.abs(single.outputs["a_p"]).max()
    assert np.abs(mixed.outputs[0, 0] - single.outputs["a_p"]).max() <= 1e-3 * scale


def test_unknown_parameter_keys_fail_on_every_engine():
    loop = closed_loop(skyhook(), damper=DAMPER)
    for engine in available_engines():
        with pytest.raises(ValueError, match="unknown parameter.*'plant_ms'.*plant_m_s"):
            simulate(loop, STEP, 0.1, engine=engine, params={"plant_ms": 500.0})
    with pytest.raises(ValueError, match="unknown parameter.*'m_s'"):
        simulate_batch(loop, STEP, 0.1, params={"m_s": 500.0})
    with pytest.raises(ValueError, match="unknown parameter.*'plant_ms'"):
        mrcontrol.compare(["skyhook"], STEP, 0.1, params={"plant_ms": 500.0})


def test_a_renamed_controller_answers_to_controller_keys():
    loop = closed_loop(skyhook(name="sky"), damper=DAMPER)
    assert "controller_c_sky" in loop.params and "sky_c_sky" not in loop.params
    soft = simulate(loop, STEP, 0.3, params={"controller_c_sky": 100.0})
    hard = simulate(loop, STEP, 0.3, params={"controller_c_sky": 8000.0})
    assert rms(soft, "F_MR") != rms(hard, "F_MR")


@pytest.mark.jax
def test_a_numpy_only_block_runs_on_numpy_and_is_refused_by_jax():
    def outfcn(t, x, u, params):
        return np.asarray([2000.0 * np.asarray(u)[0]])     # plain numpy

    plain = control.nlsys(None, outfcn, inputs=["v_s"], outputs=["F_desired"],
                          name="controller")
    loop = closed_loop(plain, damper=DAMPER)
    response = simulate(loop, STEP, 0.2)
    assert response.engine == "numpy"          # engine=None picks what can run it
    with pytest.raises(ValueError, match="engine 'jax' cannot run block.*'controller'.*"
                                         "array_namespace"):
        simulate(loop, STEP, 0.2, engine="jax")


@pytest.mark.jax
def test_compiled_code_is_reused_for_a_rebuilt_loop_and_new_values():
    simulate(closed_loop(skyhook(), damper=DAMPER), STEP, 0.2, engine="jax")
    count = len(_COMPILED)
    rebuilt = closed_loop(skyhook(5000.0), damper=mrcontrol.paper.paper_damper())
    simulate(rebuilt, mrcontrol.bump(0.02, 1.0, 10.0, 0.05), 0.2, engine="jax",
             params={"plant_m_s": 420.0})
    assert len(_COMPILED) == count


@pytest.mark.jax
def test_metric_gradient_matches_central_differences():
    loop = closed_loop(skyhook(), damper=DAMPER)
    point = {"controller_c_sky": 3000.0, "plant_c_s": 900.0}
    value, gradient = mrcontrol.metric_gradient(loop, STEP, 0.4, params=point,
                                                return_value=True)
    assert value == pytest.approx(rms(simulate(loop, STEP, 0.4, params=point), "a_p"),
                                  rel=1e-12)
    for key, h in (("controller_c_sky", 1.0), ("plant_c_s", 0.5)):
        up = rms(simulate(loop, STEP, 0.4, params={**point, key: point[key] + h}), "a_p")
        down = rms(simulate(loop, STEP, 0.4, params={**point, key: point[key] - h}), "a_p")
        central = (up - down) / (2 * h)
        assert gradient[key] == pytest.approx(central, rel=1e-3)


def test_metric_gradient_of_a_callable_metric(jax):
    loop = closed_loop(skyhook(), damper=DAMPER)

    def travel_energy(response):
        return jax.numpy.mean(response.outputs["suspension_travel"] ** 2)

    gradient = mrcontrol.metric_gradient(loop, STEP, 0.3, metric=travel_energy,
                                         params={"controller_c_sky": 3000.0})
    h = 2.0
    up, down = (rms(simulate(loop, STEP, 0.3, params={"controller_c_sky": 3000.0 + d}),
                    "suspension_travel") ** 2 for d in (h, -h))
    assert gradient["controller_c_sky"] == pytest.approx((up - down) / (2 * h), rel=1e-3)


@pytest.mark.jax
@pytest.mark.parametrize("name", sorted(mrcontrol.CONTROLLERS))
def test_numpy_and_jax_engines_agree_for_every_controller(name):
    loop = closed_loop(mrcontrol.make_controller(name), damper=DAMPER)
    # The same arithmetic in two namespaces; at one step for all laws (the
    # step a law needs for accuracy is checked by benchmarks/engine_accuracy.py),
    # over the road step and the 50 ms after it.
    numpy_run = simulate(loop, STEP, 0.15, engine="numpy", step=5e-4)
    jax_run = simulate(loop, STEP, 0.15, engine="jax", step=5e-4)
    np.testing.assert_allclose(numpy_run.outputs, jax_run.outputs, rtol=1e-8, atol=1e-8)


def test_bad_input_is_refused_before_any_simulation():
    loop = closed_loop(skyhook(), damper=DAMPER)
    with pytest.raises(ValueError, match="engine must be one of"):
        simulate(loop, STEP, 0.1, engine="fortran")
    with pytest.raises(ValueError, match="n must be >= 1"):
        simulate_batch(loop, STEP, 0.1, n=0)
    with pytest.raises(TypeError, match="n must be an integer"):
        simulate_batch(loop, STEP, 0.1, n=2.5)
    with pytest.raises(ValueError, match="roads is empty"):
        simulate_batch(loop, [], 0.1)
    with pytest.raises(ValueError, match="ambiguous.*3, 4"):
        simulate_batch(loop, STEP, 0.1, n=3, params={"plant_m_s": np.full(4, 350.0)})
    with pytest.raises(ValueError, match=r"controller_c_sky.*>= 0"):
        simulate_batch(loop, STEP, 0.1, params={"controller_c_sky": np.array([1.0, -1.0])})
    with pytest.raises(ValueError, match="GiB"):
        simulate_batch(loop, STEP, 1e7)
    with pytest.raises(ValueError, match="GiB|memory"):
        simulate(loop, STEP, 1e7, engine="python-control")
    with pytest.raises(TypeError, match="not the controller"):
        simulate_batch(skyhook(), STEP, 0.1)
    with pytest.raises(ValueError, match="multiple of step"):
        simulate_batch(loop, STEP, 0.1, dt=7e-4, step=5e-4)


def test_a_road_returning_garbage_is_named():
    loop = closed_loop(None)
    with pytest.raises(ValueError, match="input 'x_r' returned shape"):
        simulate(loop, lambda t: np.zeros(3), 0.1, engine="numpy")
    with pytest.raises(TypeError, match="real heights"):
        simulate(loop, lambda t: np.full(np.shape(t), "a"), 0.1, engine="numpy")
    with pytest.raises(ValueError, match="non-finite.*t = 0.05"):
        simulate(loop, lambda t: np.where(np.asarray(t) >= 0.05, np.nan, 0.0), 0.1,
                 engine="numpy")


def test_a_list_of_roads_on_a_block_with_another_input():
    # The plant's F_MR input is left at zero while x_r takes one road per scenario.
    roads = [mrcontrol.step(0.1, 0.1), mrcontrol.step(0.05, 0.1)]
    batch = simulate_batch(mrcontrol.quarter_car(), roads, 0.3, engine="numpy")
    values = rms(batch, "x_p")
    assert values[1] == pytest.approx(values[0] / 2, rel=1e-12)      # a linear plant

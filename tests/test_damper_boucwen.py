"""Spencer modified Bouc-Wen damper: published set, SI conversion, loops."""

import numpy as np
import pytest

import mrcontrol
from mrcontrol.damper import (
    SPENCER_1997,
    SpencerBoucWen,
    SpencerParameters,
    dissipated_energy,
    hysteresis_loop,
)


def test_published_set_in_si():
    # Spencer et al. (1997) in N, cm, V -> SI: x100 per cm, x1e4 per cm^-2.
    p = SPENCER_1997
    assert (p.c0a, p.c0b, p.k0) == (2100.0, 350.0, 4690.0)
    assert (p.c1a, p.c1b, p.k1, p.x0) == (28300.0, 295.0, 500.0, 0.143)
    assert (p.alpha_a, p.alpha_b) == (14000.0, 69500.0)
    assert (p.gamma, p.beta, p.A, p.n, p.eta, p.u_max) == (3.63e6, 3.63e6, 301.0, 2.0,
                                                           190.0, 2.25)


def test_current_maps_to_voltage_and_rest_force_is_preload():
    m = SpencerBoucWen()
    assert np.allclose(m.command_voltage([0.0, 1.0, 2.0, 3.0]), [0.0, 1.125, 2.25, 2.25])
    assert float(m.force(np.zeros(4), 0.0)) == pytest.approx(-500.0 * 0.143)


def test_bad_parameters():
    with pytest.raises(TypeError, match="SpencerParameters"):
        SpencerBoucWen({"c0a": 1.0})
    bad = SpencerParameters(**{**SPENCER_1997.__dict__, "eta": -1.0})
    with pytest.raises(ValueError, match="eta"):
        SpencerBoucWen(bad)


@pytest.mark.slow
def test_loop_grows_with_current_and_is_dissipative():
    # 5 Hz, +/-5 mm (the paper's Fig. 1 test). Measured energies per cycle:
    # 6.5, 11.6, 16.5, 26.2 J at 0, 0.5, 1, 2 A; force range 0.78 to 2.8 kN.
    model = SpencerBoucWen()
    currents = (0.0, 0.5, 1.0, 2.0)
    loops = [hysteresis_loop(model, 0.005, 5.0, i) for i in currents]
    # The dissipated energy is the area of the loop, int F v dt over the cycle.
    energies = [np.trapezoid(loop.force * loop.velocity, loop.time) for loop in loops]
    assert dissipated_energy(model, 0.005, 5.0, 1.0) == pytest.approx(energies[2],
                                                                      rel=1e-12)
    assert energies[0] > 5.0
    assert np.all(np.diff(energies) > 3.0)
    spans = [np.ptp(loop.force) for loop in loops]
    assert np.all(np.diff(spans) > 200.0)
    # Three cycles reach the steady loop: start and end force within 1 N.
    assert abs(loops[2].force[0] - loops[2].force[-1]) < 1.0


def test_coil_filter_is_first_order():
    # u' = -eta (u - v): from rest towards 2 A -> 2.25 V at rate eta.
    m = SpencerBoucWen()
    state = np.zeros(4)
    assert m.derivatives(state, 0.0, 2.0)[3] == pytest.approx(190.0 * 2.25)


# -- the default engines: z declared stiff, integrated by the ROS3 scheme --------------
#
# References from the python-control engine (LSODA, rtol 1e-9, atol 1e-12; with the
# settings of BOUC_WEN_SOLVER_SETTINGS, rtol 1e-6, the same to 1e-7 relative):
#   simulate(bouc_wen_damper(), sine_road(1.0, 5.0), 0.2, road_input="v_rel",
#            inputs={"i": 1.0}, **settings)
#   simulate(closed_loop(skyhook(), damper=SpencerBoucWen()), step(0.1, 0.05), 0.15,
#            **settings)
_BLOCK_REFERENCE = {"rms": 2121.10852884, "max": 2910.84905481, "min": -2780.64476927}
_LOOP_REFERENCE = {"rms:a_p": 11.721230982863233, "rms:a_s": 12.635921939308856,
                   "rms:x_p": 0.021418695769447296, "rms:seat_travel": 0.011938971962011914}


def test_block_alone_needs_no_step():
    # 1 m/s at 5 Hz through the damper at 1 A: z switches at every reversal, at a local
    # rate of 9e4 1/s. The default step (the model's max_step, 0.5 ms) and scheme (ROS3)
    # give the force to 1e-5 (measured); RK4 at that step is unstable in z (its force
    # RMS 85 kN, measured; it needs 2e-5 s to match).
    import mrcontrol
    from mrcontrol.damper import bouc_wen_damper

    block, road = bouc_wen_damper(), mrcontrol.sine_road(1.0, 5.0)
    assert block.mrcontrol_stiff_states == ("z",)
    response = mrcontrol.simulate(block, road, 0.2, road_input="v_rel", inputs={"i": 1.0},
                                  engine="numpy")
    force = np.asarray(response.outputs["F_MR"])
    assert np.sqrt(np.mean(force ** 2)) == pytest.approx(_BLOCK_REFERENCE["rms"], rel=1e-4)
    assert force.max() == pytest.approx(_BLOCK_REFERENCE["max"], rel=1e-4)
    assert force.min() == pytest.approx(_BLOCK_REFERENCE["min"], rel=1e-4)
    explicit = mrcontrol.simulate(block, road, 0.2, road_input="v_rel", inputs={"i": 1.0},
                                  engine="numpy", solver="rk4")
    assert np.sqrt(np.mean(np.asarray(explicit.outputs["F_MR"]) ** 2)) > \
        10 * _BLOCK_REFERENCE["rms"]


def test_short_loop_on_default_step_matches_reference():
    # The skyhook loop through the Spencer damper, 0.1 s after a 0.1 m step (the
    # hardest part of the paper's step: measured errors 0.14 % at most)
    import mrcontrol
    from mrcontrol.paper.table import paper_metrics

    loop = mrcontrol.closed_loop("skyhook", damper=SpencerBoucWen())
    response = mrcontrol.simulate(loop, mrcontrol.step(0.1, 0.05), 0.15, engine="numpy")
    metrics = paper_metrics(response)
    for name, value in _LOOP_REFERENCE.items():
        assert metrics[name] == pytest.approx(value, rel=5e-3), name


@pytest.mark.slow
def test_paper_step_on_default_engine_matches_python_control():
    # 1 s of the paper's step (0.1 m at 0.5 s), default engine and step, against the
    # python-control engine's LSODA in the same run: every Table-3 metric within 0.5 %
    import mrcontrol
    from mrcontrol.damper import BOUC_WEN_SOLVER_SETTINGS
    from mrcontrol.paper.table import paper_metrics

    loop = mrcontrol.closed_loop("skyhook", damper=SpencerBoucWen())
    default = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0)
    reference = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0,
                                   **BOUC_WEN_SOLVER_SETTINGS)
    ours, theirs = paper_metrics(default), paper_metrics(reference)
    for name in theirs:
        assert ours[name] == pytest.approx(theirs[name], rel=5e-3), name


@pytest.mark.slow
def test_gradient_through_the_stiff_scheme():
    # jax.grad through ROS3 (a Jacobian per step, differentiated again): the gradient of
    # rms(a_p) in the skyhook gain against central differences of the simulation
    import importlib.util

    import mrcontrol

    if importlib.util.find_spec("jax") is None:
        pytest.skip("JAX not installed")
    loop = mrcontrol.closed_loop("skyhook", damper=SpencerBoucWen())
    road = mrcontrol.step(0.05, 0.05)
    value, gradient = mrcontrol.metric_gradient(loop, road, 0.3, return_value=True,
                                                params={"controller_c_sky": 3000.0})

    def rms(c_sky):
        response = mrcontrol.simulate(loop, road, 0.3, engine="jax",
                                      params={"controller_c_sky": c_sky})
        return float(mrcontrol.rms(response, "a_p"))

    assert value == pytest.approx(rms(3000.0), rel=1e-10)
    difference = (rms(3001.0) - rms(2999.0)) / 2.0      # measured: equal to 1e-6 relative
    assert gradient["controller_c_sky"] == pytest.approx(difference, rel=1e-4)


def test_an_explicit_solver_on_stiff_states_warns():
    loop = mrcontrol.closed_loop(mrcontrol.skyhook(), damper=mrcontrol.SpencerBoucWen())
    with pytest.warns(UserWarning, match=r"solver 'rk4' is explicit.*damper_z"):
        mrcontrol.simulate(loop, mrcontrol.paper_step(), 0.005, engine="numpy", solver="rk4")

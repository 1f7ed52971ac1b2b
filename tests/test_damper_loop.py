"""Closed loops with the damper blocks: no algebraic loop, convergence in tau."""

import control as ct
import numpy as np
import pytest

from mrcontrol.damper import (
    BOUC_WEN_SOLVER_SETTINGS,
    AccelerationBranch,
    ChoiPolynomialDamper,
    SpencerBoucWen,
    current_driver,
    damper_inverse,
    mr_damper,
)
from mrcontrol.engine.simulation import simulate
from mrcontrol.loop.closedloop import mr_quarter_car
from mrcontrol.model.plant import quarter_car
from mrcontrol.roads import bump, step

# The paper's 0.1 m step and a 0.1 m, 2 m bump at 10 m/s, applied early
# (t0 = 0.05 s) and simulated for 0.5 s to keep the suite fast: the largest
# piston speeds (~2.9 m/s, far beyond the fitted 0.157 m/s) occur in the
# first 0.1 s after the step.
ROADS = {"step": step(0.1, 0.05), "bump": bump(0.1, 2.0, 10.0, 0.05)}


def test_mr_quarter_car_signals():
    car = mr_quarter_car()
    assert car.name == "mr_car"
    assert car.input_labels == ["x_r", "i_cmd"]
    assert car.output_labels == list(quarter_car().output_labels) + ["F_MR", "i"]


@pytest.mark.slow
@pytest.mark.parametrize("road", sorted(ROADS))
def test_no_algebraic_loop_constant_current(road):
    resp = simulate(mr_quarter_car(), ROADS[road], 0.5, inputs={"i_cmd": 1.0})
    v = np.asarray(resp.outputs["v_rel"])
    assert np.abs(v).max() > 1.0  # the run leaves the fitted range, as intended
    assert np.allclose(np.asarray(resp.outputs["i"]), 1.0)


def test_no_algebraic_loop_with_inverse_in_the_loop():
    # Inverse -> driver -> damper -> plant -> v_rel -> inverse and damper.
    system = ct.interconnect(
        [quarter_car(), damper_inverse(), current_driver(), mr_damper()],
        inputs=["x_r", "F_desired"], outputs=["x_s", "a_s", "F_MR", "i", "i_cmd", "v_rel"],
        check_unused=False)
    resp = simulate(system, ROADS["step"], 0.5, inputs={"F_desired": 800.0})
    f, i = np.asarray(resp.outputs["F_MR"]), np.asarray(resp.outputs["i"])
    # 800 N is out of reach at times (the step drives the piston at ~3 m/s):
    # the current then sits at the bound whose force is nearer.
    model = ChoiPolynomialDamper().with_branch(AccelerationBranch())
    z, v = resp.states[list(resp.state_labels).index("damper_z")], resp.outputs["v_rel"]
    ends = [model.state_force(z[None, :], v, current) for current in (0.0, 2.0)]
    at_bound = (i == 0.0) | (i == 2.0)
    other = np.where(i == 0.0, ends[1], ends[0])
    assert np.count_nonzero(i == 0.0) > 10 and np.count_nonzero(i == 2.0) > 10
    assert np.all(np.abs(f - 800.0)[at_bound] <= np.abs(other - 800.0)[at_bound] + 1e-6)
    # Where the current is not clipped, the damper gives the requested force:
    # both filter states see the same v_rel and take the same RK4 steps, so
    # the inverse is exact to rounding (1e-9 N is 1e-12 of the force).
    free = (i > 1e-6) & (i < 2.0 - 1e-6)
    assert free.sum() > 50
    assert np.max(np.abs(f[free] - 800.0)) < 1e-9


def test_bouc_wen_swaps_in():
    model = SpencerBoucWen()
    car = mr_quarter_car(damper=mr_damper(model))
    assert car.input_labels == ["x_r", "i_cmd"]
    # 0.15 s: the first half of the bump, enough to move the piston.
    resp = simulate(car, ROADS["bump"], 0.15, inputs={"i_cmd": 1.0},
                    **BOUC_WEN_SOLVER_SETTINGS)
    # The loop runs Spencer's damper: its force is the model's force of the
    # block's states, the accumulator preload -k1 x0 = -71.5 N at rest ...
    labels = list(resp.state_labels)
    state = np.vstack([resp.states[labels.index(f"damper_{s}")] for s in "xyzu"])
    v, f = np.asarray(resp.outputs["v_rel"]), np.asarray(resp.outputs["F_MR"])
    np.testing.assert_allclose(f, model.force(state, v), rtol=1e-9, atol=1e-9)
    assert f[0] == pytest.approx(-71.5, abs=1e-9)
    # ... and the current acts through the coil filter: from rest to
    # 1 A -> 1.125 V as u(t) = 1.125 (1 - exp(-eta t)), eta = 190 1/s.
    t = np.asarray(resp.time)
    early = t < 0.03
    np.testing.assert_allclose(state[3, early], 1.125 * (1.0 - np.exp(-190.0 * t[early])),
                               rtol=1e-4, atol=1e-6)
    # The Choi damper, at the same current, has neither (rest force -20.3 N,
    # no coil state).
    choi = simulate(mr_quarter_car(), ROADS["bump"], 0.15, inputs={"i_cmd": 1.0})
    assert abs(choi.outputs["F_MR"][0] + 71.5) > 20.0 and choi.state_labels[-1] == "damper_z"


def test_closed_loop_converges_as_tau_is_refined():
    # Step, 1 A, tau = 2, 1, 0.5 ms against 0.25 ms, each at the step its
    # filter declares (min(1 ms, tau)). Measured: sprung-mass displacement
    # within 0.4 mm and RMS sprung acceleration within 0.3 % (8.08-8.09
    # against 8.10 m/s^2). The force itself does not converge pointwise: near
    # rest the Choi branches give +/-1 kN at v = 0 and the loop chatters at an
    # amplitude set by the plant, not by tau (see docs/damper.rst), so the
    # check is on motion quantities, with bounds 2-5x the measured spread.
    out = {}
    for tau in (2e-3, 1e-3, 5e-4, 2.5e-4):
        car = mr_quarter_car(damper=mr_damper(branch=AccelerationBranch(tau=tau)))
        resp = simulate(car, ROADS["step"], 0.5, inputs={"i_cmd": 1.0})
        out[tau] = (np.asarray(resp.outputs["x_s"]), np.asarray(resp.outputs["a_s"]))
    ref_x, ref_a = out[2.5e-4]
    ref_rms = np.sqrt(np.mean(ref_a**2))
    for tau in (2e-3, 1e-3, 5e-4):
        x, a = out[tau]
        assert np.max(np.abs(x - ref_x)) < 1e-3
        assert abs(np.sqrt(np.mean(a**2)) - ref_rms) / ref_rms < 5e-3

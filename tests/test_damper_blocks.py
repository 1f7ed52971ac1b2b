"""Damper, driver and inverse blocks: signals, broadcasting, saturation, NaN."""

import control as ct
import numpy as np
import pytest

from mrcontrol.damper import (
    AccelerationBranch,
    ChoiPolynomialDamper,
    DamperModel,
    SpencerBoucWen,
    current_driver,
    damper_inverse,
    hysteresis_loop,
    mr_damper,
    plot_hysteresis,
)

RNG = np.random.default_rng(3)
N = 5


def _blocks():
    return [mr_damper(), mr_damper(SpencerBoucWen()), damper_inverse(),
            current_driver(), current_driver(time_constant=0.01)]


def _random_io(block):
    x = RNG.uniform(-0.01, 0.01, (block.nstates, N))
    u = np.vstack([RNG.uniform(-0.3, 0.3, N) if name in ("v_rel",)
                   else RNG.uniform(0.0, 2.0, N) if name in ("i", "i_cmd")
                   else RNG.uniform(-2000, 2000, N) for name in block.input_labels])
    return x, u


def test_signal_names():
    d, bw, inv, drv, lag = _blocks()
    assert (d.name, d.input_labels, d.output_labels, d.state_labels) == (
        "damper", ["v_rel", "i"], ["F_MR"], ["z"])
    assert (bw.input_labels, bw.output_labels) == (["v_rel", "i"], ["F_MR"])
    assert (inv.name, inv.input_labels, inv.output_labels) == (
        "inverse", ["F_desired", "v_rel"], ["i_cmd"])
    assert (drv.name, drv.input_labels, drv.output_labels, drv.nstates) == (
        "driver", ["i_cmd"], ["i"], 0)
    assert lag.nstates == 1
    for block in _blocks():
        assert isinstance(block, ct.NonlinearIOSystem)
        assert not block.params  # values are bound in closures


@pytest.mark.parametrize("index", range(5))
def test_batch_axis_broadcasts(index):
    # The raw block functions (python-control's _out flattens).
    block = _blocks()[index]
    x, u = _random_io(block)
    y = block.outfcn(0.0, x, u, {})
    assert y.shape == (block.noutputs, N)
    cols = [block.outfcn(0.0, x[:, k], u[:, k], {}) for k in range(N)]
    assert all(c.shape == (block.noutputs,) for c in cols)
    assert np.allclose(y, np.column_stack(cols), rtol=1e-12, atol=1e-12)
    if block.nstates:
        dx = block.updfcn(0.0, x, u, {})
        assert dx.shape == (block.nstates, N)
        cols = [block.updfcn(0.0, x[:, k], u[:, k], {}) for k in range(N)]
        assert all(c.shape == (block.nstates,) for c in cols)
        assert np.allclose(dx, np.column_stack(cols), rtol=1e-12, atol=1e-12)


def test_damper_block_matches_model_and_saturates_current():
    model = ChoiPolynomialDamper()
    branch = AccelerationBranch(tau=1e-3, a_eps=0.1)
    d = mr_damper(model, branch=branch)
    z, v = 0.1, 0.1005  # a_hat = +0.5 m/s^2 -> mostly lower curve
    w = float(branch.upper_weight(z, v))
    assert 0.0 < w < 0.01
    f = d._out(0.0, np.array([z]), np.array([v, 1.2]))
    assert f[0] == pytest.approx(float(model.force(v, 1.2, w)), rel=1e-12)
    # Outside [0, i_max] the block saturates (the direct API would raise).
    hi = d._out(0.0, np.array([z]), np.array([v, 5.0]))
    lo = d._out(0.0, np.array([z]), np.array([v, -1.0]))
    assert hi[0] == pytest.approx(float(model.force(v, 2.0, w)))
    assert lo[0] == pytest.approx(float(model.force(v, 0.0, w)))


def test_inverse_block_inverts_damper_block():
    d, inv = mr_damper(), damper_inverse()
    x = np.array([[0.0, 0.05, -0.1]])
    v = np.array([0.02, 0.3, -0.12])
    i = np.array([0.3, 1.0, 1.9])
    f = d.outfcn(0.0, x, np.vstack([v, i]), {})[0]
    i_back = inv.outfcn(0.0, x, np.vstack([f, v]), {})[0]
    assert np.allclose(i_back, i, atol=1e-9)


def test_driver_saturates_and_lags():
    drv = current_driver(i_max=2.0)
    assert np.allclose(drv._out(0.0, [], np.array([[-1.0, 0.7, 3.0]])), [[0.0, 0.7, 2.0]])
    lag = current_driver(time_constant=0.02)
    t = np.linspace(0.0, 0.1, 201)
    r = ct.input_output_response(lag, t, np.full_like(t, 5.0), [0.0],
                                 solve_ivp_kwargs={"max_step": 1e-3, "rtol": 1e-8})
    # First-order lag towards the saturated 2 A: i(T) = 2 (1 - e^-1).
    assert np.asarray(r.outputs)[40] == pytest.approx(2.0 * (1 - np.exp(-1.0)), rel=1e-4)


def test_bad_arguments():
    with pytest.raises(ValueError, match="time_constant"):
        current_driver(time_constant=0.0)
    with pytest.raises(ValueError, match="i_max"):
        current_driver(i_max=-1.0)
    with pytest.raises(TypeError, match="model"):
        mr_damper("choi")
    class Viscous(DamperModel):          # a model without an inverse
        i_max = 2.0

        def force_xp(self, state, velocity, current):
            return 1000.0 * velocity

    with pytest.raises(TypeError, match="offers no inverse"):
        damper_inverse(Viscous())
    with pytest.raises(ValueError, match="tau"):
        AccelerationBranch(tau=0.0)
    with pytest.raises(TypeError, match="branch"):
        mr_damper(SpencerBoucWen(), branch=AccelerationBranch())


@pytest.mark.parametrize("index", range(4))
def test_nan_input_raises_naming_signal(index):
    block = _blocks()[index]
    x, u = _random_io(block)
    u[-1, 2] = np.nan
    with pytest.raises(ValueError, match=repr(block.input_labels[-1])):
        block.outfcn(0.0, x, u, {})


@pytest.mark.slow
def test_branch_filter_converges_on_prescribed_motion():
    # 5 Hz, +/-5 mm, 1 A: block force against the exact-branch force. The
    # error comes from the switch lag ~tau, so it must fall about linearly
    # with tau until the a_eps blend and the sampling floor (~0.03 N) take over.
    # Measured mean |error|: 0.26, 0.12, 0.061, 0.038 N for tau = 4, 2, 1, 0.5 ms.
    # The branch state settles within a few tau, so one cycle before the
    # measured one is enough (cycles=2).
    model = ChoiPolynomialDamper()
    w = 2 * np.pi * 5.0
    errors = []
    for tau in (4e-3, 2e-3, 1e-3, 5e-4):
        loop = hysteresis_loop(mr_damper(model, branch=AccelerationBranch(tau=tau)),
                               0.005, 5.0, 1.0, cycles=2, points_per_cycle=1000)
        accel = -0.005 * w * w * np.sin(w * loop.time)
        exact = model.force(loop.velocity, 1.0, np.where(accel > 0, 0.0, 1.0))
        errors.append(np.mean(np.abs(loop.force - exact)))
    assert np.all(np.diff(errors) < 0)
    assert errors[0] / errors[2] > 3.0  # 4x refinement, first-order -> ~4
    assert errors[-1] < 0.1


def test_plot_hysteresis_draws_both_views():
    cplt = plot_hysteresis(ChoiPolynomialDamper(), 0.005, 5.0, (0.0, 2.0), cycles=2)
    assert isinstance(cplt, ct.ControlPlot) and cplt.axes.shape == (1, 2)
    ax_x, ax_v = cplt.axes[0]
    assert len(ax_x.lines) == len(ax_v.lines) == 2
    x, f = ax_x.lines[1].get_data()
    v, _ = ax_v.lines[1].get_data()
    # Axes in mm and mm/s: the 5 Hz, +/-5 mm test spans +/-5 mm and +/-157 mm/s.
    assert np.max(x) == pytest.approx(5.0, rel=1e-3)
    assert np.max(v) == pytest.approx(157.08, rel=1e-3)
    assert np.ptp(f) > 6000.0  # 2 A loop spans about -3.25 to +3.26 kN

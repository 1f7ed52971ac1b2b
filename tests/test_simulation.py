import control
import numpy as np
import pytest
import scipy.integrate

import mrcontrol
from mrcontrol import bump, passive_statespace, quarter_car, rms, simulate, step


def test_response_signals_are_addressable_by_name():
    resp = simulate(quarter_car(), step(0.1, 0.5), 2.0)
    assert isinstance(resp, control.TimeResponseData)
    assert resp.time.shape == (2001,)
    np.testing.assert_allclose(resp.time, np.arange(2001) * 1e-3, atol=1e-12)
    assert resp.outputs["x_p"].shape == (2001,)
    assert resp.states["v_s"].shape == (2001,)
    np.testing.assert_array_equal(resp.inputs["x_r"], np.where(resp.time >= 0.5, 0.1, 0.0))


def test_nonlinear_block_and_linear_model_agree():
    road = bump(0.05, 1.0, 8.0, 0.3)
    tight = {"rtol": 1e-10, "atol": 1e-13}
    a = simulate(quarter_car(), road, 1.5, solve_ivp_kwargs=tight)
    b = simulate(passive_statespace(), road, 1.5, solve_ivp_kwargs=tight)
    # Same ODE; at rtol 1e-10 the adaptive solver's global error (which a
    # different rounding of the right-hand side can change) is ~1e-9 of
    # each signal's range, far below any modelling difference.
    scale = np.abs(b.outputs).max(axis=1, keepdims=True)
    assert np.all(np.abs(a.outputs - b.outputs) <= 1e-7 * scale)


def _reference_bump_response(road, duration):
    """The linear car's exact first-order-hold response on a 10 us grid."""
    t = np.arange(100001) * (duration / 100000)
    sys = passive_statespace()[["x_us", "a_p"], ["x_r"]]
    return control.forced_response(sys, t, road(t))


@pytest.mark.parametrize("t0", np.random.default_rng(7).uniform(0.05, 0.9, 4).round(7))
def test_a_short_bump_anywhere_in_the_window_is_seen(t0):
    # A 10 cm long bump at 20 m/s lasts 5 ms, five steps of the default 1 ms
    # grid, which the engine cuts at the bump's start and end (its breakpoints)
    # wherever in the window it lies.
    road = bump(0.05, 0.1, 20.0, float(t0))
    resp = simulate(quarter_car(), road, 1.0)
    ref = _reference_bump_response(road, 1.0)
    wheel_ref = np.interp(resp.time, ref.time, ref.outputs[0])
    assert np.abs(wheel_ref).max() > 1e-3      # the bump really moves the wheel
    # Reference: 10 us linear interpolation of the haversine, error
    # ~ h^2/8 * max|x_r''| = 1.25e-11 * 0.025 * (2 pi / 5 ms)^2 ~ 5e-7 m.
    np.testing.assert_allclose(resp.outputs["x_us"], wheel_ref, atol=1e-6)


def test_step_rms_converges_as_output_sampling_is_refined():
    values = [rms(simulate(quarter_car(), step(0.1, 0.5), 4.0, dt=dt), "a_p")
              for dt in (4e-3, 2e-3, 1e-3, 5e-4)]
    diffs = np.abs(np.diff(values))
    assert np.all(diffs[1:] < diffs[:-1])          # monotone convergence
    assert diffs[-1] < 1e-4 * values[-1]


def _step_error(**solver):
    """Largest error of the seat on a 10 cm step (relative), against the exact answer.

    The exact answer is the linear car's step response by the matrix
    exponential (``control.forced_response`` of a constant input), shifted
    to the step at 0.5 s.
    """
    resp = simulate(quarter_car(), step(0.1, 0.5), 1.0, dt=0.01, engine="python-control",
                    **solver)
    after = resp.time >= 0.5
    sys = passive_statespace()[["x_p"], ["x_r"]]
    exact = np.zeros_like(resp.time)
    exact[after] = 0.1 * control.forced_response(sys, resp.time[after] - 0.5,
                                                 np.ones(after.sum())).outputs
    return float(np.abs(resp.outputs["x_p"] - exact).max() / np.abs(exact).max())


def test_user_tolerances_change_the_answer():
    # Measured: default options (rtol 1e-6, atol 1e-9) 5e-9, tight 4e-13,
    # loose 1.4e-2. A tolerance dropped on the way to the solver would give
    # the default's error, which fails either bound by a factor of >= 50.
    default = _step_error()
    tight = _step_error(solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-13})
    loose = _step_error(solve_ivp_kwargs={"rtol": 1e-1, "atol": 1e-1})
    assert tight < 1e-10 < default < 1e-4 < loose, (tight, default, loose)


def test_user_solver_options_reach_solve_ivp(monkeypatch):
    calls, solve_ivp = [], scipy.integrate.solve_ivp

    def spy(*args, **kwargs):
        calls.append(kwargs)
        return solve_ivp(*args, **kwargs)

    monkeypatch.setattr(scipy.integrate, "solve_ivp", spy)   # python-control calls it so
    simulate(quarter_car(), step(0.1, 0.5), 1.0, solve_ivp_method="LSODA",
             solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12, "first_step": 1e-5,
                               "max_step": 0.05})
    assert len(calls) == 2                       # one per piece: cut at the step
    for kwargs in calls:
        assert kwargs["method"] == "LSODA" and kwargs["first_step"] == 1e-5
        assert kwargs["rtol"] == 1e-9 and kwargs["atol"] == 1e-12
        assert kwargs["max_step"] == 0.05        # a step road sets no lower limit
    with pytest.raises(ValueError):
        simulate(quarter_car(), step(0.1, 0.5), 1.0, solve_ivp_method="NoSuchMethod")


def test_inputs_other_than_the_road():
    # A constant damper force of 441.3 N lowers the body by F (1/k_s + 1/k_t)...
    resp = simulate(quarter_car(), lambda t: 0.0, 15.0, dt=0.01, inputs={"F_MR": 100.0})
    p = mrcontrol.QuarterCarParams()
    # ... no: F_MR pulls body down and wheel up, so only the suspension spring
    # deflects: x_s - x_us = -F / k_s, and the tyre carries nothing extra.
    assert resp.outputs["suspension_travel"][-1] == pytest.approx(-100.0 / p.k_s, rel=1e-4)
    assert resp.outputs["x_us"][-1] == pytest.approx(0.0, abs=1e-7)
    time_varying = simulate(quarter_car(), lambda t: 0.0, 0.5, inputs={"F_MR": step(50.0, 0.2)})
    assert time_varying.inputs["F_MR"][-1] == 50.0


@pytest.mark.parametrize("duration", [0.0, -1.0, np.nan, np.inf])
def test_duration_must_be_positive(duration):
    with pytest.raises(ValueError, match="duration"):
        simulate(quarter_car(), step(), duration)


def test_bad_arguments_are_named():
    car = quarter_car()
    with pytest.raises(TypeError, match="duration"):
        simulate(car, step(), "4")
    with pytest.raises(ValueError, match="dt"):
        simulate(car, step(), 1.0, dt=0.0)
    with pytest.raises(ValueError, match="dt must be <= duration"):
        simulate(car, step(), 1.0, dt=2.0)
    with pytest.raises(TypeError, match="road"):
        simulate(car, 0.1, 1.0)
    with pytest.raises(TypeError, match="system"):
        simulate("car", step(), 1.0)
    with pytest.raises(ValueError, match="no input 'i_cmd'.*x_r, F_MR"):
        simulate(car, step(), 1.0, inputs={"i_cmd": 1.0})
    with pytest.raises(ValueError, match="road_input"):
        simulate(car, step(), 1.0, road_input="road")
    with pytest.raises(ValueError, match=r"inputs\['F_MR'\]"):
        simulate(car, step(), 1.0, inputs={"F_MR": np.nan})
    with pytest.raises(ValueError, match="x0"):
        simulate(car, step(), 1.0, x0=[0.0] * 5)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_road_raises_with_time(bad):
    road = lambda t: np.where(t > 0.3, bad, 0.0)  # noqa: E731
    with pytest.raises(ValueError, match=r"input 'x_r' returned a non-finite value .* t = 0\.3"):
        simulate(quarter_car(), road, 1.0)


def test_scalar_only_road_functions_are_accepted():
    # A plain callable declares no breakpoint. A jump on the 1 ms grid (0.5 s)
    # is met as the step road's is (a step reads its end just before it): the
    # same response. A jump inside a step (0.5003 s) is integrated across that
    # step instead of cut there: the response lags by less than the step.
    for t0 in (0.5, 0.5003):
        resp = simulate(quarter_car(), lambda t, t0=t0: 0.1 if t >= t0 else 0.0, 1.0)
        ref = simulate(quarter_car(), step(0.1, t0), 1.0)
        error = np.abs(resp.outputs["x_p"] - ref.outputs["x_p"]).max()
        if t0 == 0.5:
            assert error <= 1e-12 * np.abs(ref.outputs["x_p"]).max()
        else:
            assert 0 < error <= 1e-3 * np.abs(ref.outputs["v_p"]).max()

"""The clairvoyant semi-active optimum, the active lower bound and the controller gap."""

import control
import numpy as np
import pytest
import scipy.optimize

import mrcontrol
from mrcontrol.analysis import active_bound, held_signal, optimal
from mrcontrol.analysis.objectives import _CurrentProblem, objective_metric

# A short, early step: the car is excited from 0.1 s on, 0.5 s in all.
ROAD = mrcontrol.step(0.05, 0.1)
DURATION = 0.5


# -- bad input: refused by name, before anything is simulated or compiled ---------------------

@pytest.fixture
def no_engine(monkeypatch):
    """Make any simulation or compilation fail loudly: the checks must come first."""
    def refuse(*args, **kwargs):
        raise AssertionError("simulated or compiled before the arguments were checked")

    monkeypatch.setattr(optimal, "prepare", refuse)
    monkeypatch.setattr(optimal, "simulate", refuse)


@pytest.mark.parametrize("options, argument", [
    ({"metric": "vdv"}, "metric"),
    ({"metric": "power"}, "metric"),
    ({"metric": "no_such_metric"}, "metric"),
    ({"bounds": (0.0, 3.0)}, "bounds"),
    ({"bounds": (-0.5, 1.0)}, "bounds"),
    ({"bounds": (1.0, 1.0)}, "bounds"),
    ({"sample_time": 0.3}, "sample_time"),
    ({"sample_time": 0.0015}, "sample_time"),
    ({"constraints": {"suspension_travel": -1.0}}, "constraints"),
    ({"constraints": {"crest_factor": "passive"}}, "constraints"),
    ({"starts": {"mine": np.ones(3)}}, "starts"),
    ({"default_starts": False}, "starts"),
])
def test_bad_input_is_refused_by_name(no_engine, options, argument):
    with pytest.raises(ValueError, match=argument):
        mrcontrol.optimal_current(mrcontrol.mr_quarter_car(), ROAD, DURATION, **options)


@pytest.mark.parametrize("argument", ["default_starts", "active"])
@pytest.mark.parametrize("value", ["no", np.nan, [0], 1, None])
def test_a_flag_that_is_not_a_bool_is_refused(no_engine, argument, value):
    with pytest.raises(TypeError, match=f"{argument} must be True or False"):
        mrcontrol.optimal_current(mrcontrol.mr_quarter_car(), ROAD, DURATION,
                                  **{argument: value})


def _current_response(time, current):
    return control.TimeResponseData(np.asarray(time, dtype=float),
                                    np.asarray(current, dtype=float)[None], output_labels=["i"],
                                    issiso=False)


def test_current_trajectory_holds_the_mean_per_period():
    response = _current_response(np.arange(5) * 0.1, [1.0, 3.0, 0.5, 1.5, 9.0])
    np.testing.assert_allclose(optimal.current_trajectory(response, 0.2), [2.0, 1.0])


@pytest.mark.parametrize("response, sample_time, error, argument", [
    (np.nan, 0.2, TypeError, "response"),
    (_current_response([0.0, 0.1, 0.2], [1.0, np.nan, 1.0]), 0.2, ValueError, "response"),
    (_current_response([0.0, 0.1, 0.3], [1.0, 1.0, 1.0]), 0.1, ValueError, "response"),
    (_current_response([0.0], [1.0]), 0.1, ValueError, "response"),
    (control.TimeResponseData(np.arange(3) * 0.1, np.ones((1, 3)), output_labels=["x_p"],
                              issiso=False), 0.1, ValueError, "response has no output 'i'"),
    (_current_response(np.arange(5) * 0.1, np.ones(5)), np.nan, ValueError, "sample_time"),
    (_current_response(np.arange(5) * 0.1, np.ones(5)), 0.3, ValueError, "sample_time"),
    (_current_response(np.arange(5) * 0.1, np.ones(5)), 0.05, ValueError, "sample period"),
])
def test_current_trajectory_refuses_bad_input_by_name(response, sample_time, error, argument):
    with pytest.raises(error, match=argument):
        optimal.current_trajectory(response, sample_time)


def test_a_system_without_current_input_is_refused(no_engine):
    with pytest.raises(ValueError, match="system.*i_cmd"):
        mrcontrol.optimal_current(mrcontrol.closed_loop(None), ROAD, DURATION)
    with pytest.raises(TypeError, match="system"):
        mrcontrol.optimal_current("mr_car", ROAD, DURATION)


def test_active_bound_refuses_a_metric_that_is_not_quadratic():
    with pytest.raises(ValueError, match="metric.*not quadratic"):
        active_bound(ROAD, DURATION, metric="peak:a_p")
    with pytest.raises(ValueError, match="sample_time"):
        active_bound(ROAD, DURATION, sample_time=0.3)
    with pytest.raises(ValueError, match="feedthrough"):
        active_bound(ROAD, DURATION, metric="rms:a_s")


def test_held_signal_holds_each_value_over_its_period():
    road = held_signal([1.0, 2.0, 3.0], 0.1)
    assert road.breakpoints == pytest.approx((0.1, 0.2))
    t = np.array([0.0, 0.05, np.nextafter(0.1, 0.0), 0.1, 0.25, 0.5])
    np.testing.assert_array_equal(road(t), [1.0, 1.0, 1.0, 2.0, 3.0, 3.0])


# -- the active bound against an independent solution of the same problem ---------------------

def _dense_problem(dt, n, signals, car=None):
    """Free responses and the ZOH force-to-signal matrices, built with python-control."""
    passive = mrcontrol.simulate(mrcontrol.closed_loop(None, car=car), ROAD, n * dt, dt=dt)
    plant = mrcontrol.passive_statespace(car)
    discrete = control.c2d(plant[[plant.output_labels.index(s) for s in signals], 1], dt, "zoh")
    matrices = {}
    for k, s in enumerate(signals):
        pulse = np.zeros(n + 1)
        pulse[0] = 1.0
        g = control.forced_response(discrete[k, 0], T=np.arange(n + 1) * dt, U=pulse).outputs
        column = np.concatenate([[0.0], g[1:]])          # the sample at 0 sees no force
        matrices[s] = np.array([np.roll(column, j) * (np.arange(n + 1) >= j)
                                for j in range(n)]).T    # (n + 1, n)
        free = passive.outputs[passive.output_labels.index(s)]
        matrices[s] = (np.asarray(free, dtype=float), matrices[s])
    return matrices


@pytest.mark.slow
def test_active_bound_equals_an_independent_constrained_solution():
    dt, n = 1e-2, 50
    bound = active_bound(ROAD, n * dt, metric="rms:a_p", sample_time=dt,
                         constraints={"suspension_travel": 0.6 * 0.0063})
    (free_a, ga), (free_s, gs) = _dense_problem(dt, n, ["a_p", "suspension_travel"]).values()
    limit = bound.constraints["suspension_travel"]["limit"]
    scale = 1e3                                            # forces in kN for SLSQP

    def mean_square(free, g, f):
        return float(np.mean((free + g @ (scale * f))**2))

    def gradient(free, g, f):
        return 2 * scale * g.T @ (free + g @ (scale * f)) / free.size

    result = scipy.optimize.minimize(
        lambda f: mean_square(free_a, ga, f), np.zeros(n), method="SLSQP",
        jac=lambda f: gradient(free_a, ga, f),
        constraints=[{"type": "ineq",
                      "fun": lambda f: 1.0 - mean_square(free_s, gs, f) / limit**2,
                      "jac": lambda f: -gradient(free_s, gs, f) / limit**2}],
        options={"maxiter": 1000, "ftol": 1e-15})
    # (SLSQP may end on "positive directional derivative" at the optimum: check feasibility)
    assert mean_square(free_s, gs, result.x) <= limit**2 * (1 + 1e-6)
    independent = np.sqrt(result.fun)
    # weak duality: the bound is at most the primal optimum, and equal at the dual optimum
    assert bound.value <= independent * (1 + 1e-6)
    assert bound.value == pytest.approx(independent, rel=1e-4)
    assert bound.constraints["suspension_travel"]["value"] <= limit * (1 + 1e-5)
    # the force reproduces its own value through the independent matrices
    assert np.sqrt(mean_square(free_a, ga, bound.force / scale)) == \
        pytest.approx(bound.value, rel=1e-6)


@pytest.mark.slow
def test_active_bound_with_weighting_solves_its_normal_equations():
    dt, n = 1e-3, 200
    limit = 0.7 * 0.0063
    bound = active_bound(ROAD, n * dt, metric="a_w", sample_time=dt,
                         constraints={"suspension_travel": limit})
    (free_a, ga), (free_s, gs) = _dense_problem(dt, n, ["a_p", "suspension_travel"]).values()
    weighting = objective_metric("a_w", dt, n + 1)
    free_w = weighting.filtered(free_a)
    gw = np.column_stack([weighting.filtered(ga[:, j]) for j in range(n)])
    mu = bound.multipliers["suspension_travel"]
    assert mu > 0
    # the Lagrangian's minimiser at the dual optimum, by the dense normal equations
    w_a, w_s = 1.0 / np.mean(free_w**2), mu / limit**2
    stacked = np.vstack([np.sqrt(w_a) * gw, np.sqrt(w_s) * gs])
    rhs = -np.concatenate([np.sqrt(w_a) * free_w, np.sqrt(w_s) * free_s])
    force = np.linalg.solve(stacked.T @ stacked, stacked.T @ rhs)
    a_w = np.sqrt(np.mean((free_w + gw @ force)**2))
    travel = np.sqrt(np.mean((free_s + gs @ force)**2))
    assert a_w == pytest.approx(bound.value, rel=1e-4)
    assert travel == pytest.approx(limit, rel=1e-4)


def test_without_constraint_an_ideal_actuator_isolates_the_seat():
    bound = active_bound(ROAD, DURATION, metric="rms:a_p", sample_time=5e-3)
    assert bound.value < 1e-6 * bound.passive


# -- the semi-active optimum (compiles the open loop's gradient: slow) -------------------------

@pytest.fixture(scope="module")
def best():
    return mrcontrol.optimal_current(
        mrcontrol.mr_quarter_car(), ROAD, DURATION, metric="rms:a_p", sample_time=0.025,
        maxiter=25, starts={"1 A": 1.0, "add": mrcontrol.add_controller()})


@pytest.mark.slow
def test_the_optimum_is_never_worse_than_its_starts(best):
    assert set(best.starts) == {"0 A", "2 A", "skyhook", "fuzzy", "1 A", "add"}
    assert best.metric <= min(best.starts.values()) * (1 + 1e-9)
    assert best.metric < best.passive
    assert best.current.shape == (20,)
    assert np.all((best.current >= 0.0) & (best.current <= 2.0))
    # the metric is the registry's on the returned response
    assert best.metric == pytest.approx(mrcontrol.evaluate_metric(best.response, "rms:a_p"),
                                        rel=1e-9)
    assert len(best.history) > 0
    axes = best.plot()
    assert len(axes) == 2 and axes[0].get_ylabel() == "current (A)"


@pytest.mark.slow
def test_bound_ordering_active_semiactive_controllers(best):
    assert best.active_bound.value <= best.metric
    for name in ("skyhook", "fuzzy", "add"):
        loop = mrcontrol.closed_loop(mrcontrol.make_controller(name))
        value = mrcontrol.evaluate_metric(mrcontrol.simulate(loop, ROAD, DURATION), "rms:a_p")
        assert best.metric <= value * (1 + 1e-3), name


@pytest.mark.slow
def test_the_gradient_matches_central_differences():
    system = mrcontrol.mr_quarter_car()
    n, sample_time = 10, 0.05
    terms = [objective_metric("rms:a_p", 1e-3, 501, labels=system.output_labels)]
    spec, problem, column, idx_stage, idx_sample = optimal._setup(
        system, ROAD, DURATION, terms, n, sample_time, 1e-3, None, None)
    objective = _CurrentProblem(spec, problem, terms, idx_stage, idx_sample, column, 501, 1.0,
                                np.ones(0), 0.0)
    rng = np.random.default_rng(3)
    for theta in (np.full(n, 1.0), rng.uniform(0.3, 1.7, n)):
        _, grad, _ = objective.evaluate(theta)
        h = 1e-5
        for k in (2, 4, 7):
            step = np.zeros(n)
            step[k] = h
            central = (objective.values(theta + step)[0]
                       - objective.values(theta - step)[0]) / (2 * h)
            # central differences err by O(h^2) and by rounding ~1e-16 / h
            assert grad[k] == pytest.approx(central, rel=1e-5, abs=1e-9)


@pytest.mark.slow
def test_controller_gap_table_orders_the_bound_optimum_and_controllers():
    table = mrcontrol.controller_gap(["skyhook", "add"], {"step": ROAD}, DURATION,
                                     metric="rms:a_p", sample_time=0.05, maxiter=15)
    assert list(table.columns) == list(mrcontrol.studies.GAP_COLUMNS)
    assert len(table) == 2
    assert (table["active_bound"] <= table["optimum"]).all()
    assert (table["optimum"] <= table["value"] * (1 + 1e-3)).all()
    assert (table["share"] <= 1 + 1e-3).all()


@pytest.mark.slow
def test_constraints_hold_at_the_optimum():
    best = mrcontrol.optimal_current(
        mrcontrol.mr_quarter_car(), ROAD, DURATION, metric="rms:a_p", sample_time=0.05,
        maxiter=15, default_starts=False, starts={"1 A": 1.0},
        constraints={"suspension_travel": "passive"})
    reached = best.constraints["suspension_travel"]
    # a quadratic penalty of weight 1000 leaves at most a small relative excess
    assert reached["value"] <= reached["limit"] * 1.01
    assert best.active_bound.constraints["suspension_travel"]["limit"] == \
        pytest.approx(reached["limit"])
    assert best.active_bound.value <= best.metric


def test_controller_gap_refuses_unknown_controllers_and_metrics():
    with pytest.raises(ValueError, match="controllers"):
        mrcontrol.controller_gap(["no_such_law"], {"step": ROAD}, DURATION)
    with pytest.raises(ValueError, match="metric"):
        mrcontrol.controller_gap(["skyhook"], {"step": ROAD}, DURATION, metric="vdv")
    with pytest.raises(TypeError, match="active must be True or False"):
        mrcontrol.controller_gap(["skyhook"], {"step": ROAD}, DURATION, active="no")


@pytest.mark.parametrize("options, error, argument", [
    ({"classes": ["A", "Z"]}, ValueError, r"classes\[1\]"),
    ({"classes": [0.5]}, ValueError, r"classes\[0\]"),
    ({"speeds": [10.0, -1.0]}, ValueError, r"speeds\[1\]"),
    ({"speeds": "fast"}, TypeError, "speeds"),
    ({"seed": 1.5}, TypeError, "seed"),
    ({"seed": -1, "speeds": ()}, ValueError, "seed"),     # checked with no random road too
    ({"duration": np.nan}, ValueError, "duration"),
])
def test_gap_roads_refuses_bad_input_by_name(options, error, argument):
    with pytest.raises(error, match=argument):
        mrcontrol.studies.gap_roads(**options)


def test_gap_roads_names_each_class_and_speed():
    roads = mrcontrol.studies.gap_roads(1.0, classes=["B"], speeds=[10.0, 20.0])
    assert list(roads) == ["step", "bump", "ISO B 10 m/s", "ISO B 20 m/s"]


def test_a_passive_limit_of_zero_is_refused_before_optimising():
    # the step comes after the duration: the passive car's travel is 0, no limit at all
    late = mrcontrol.step(0.05, 0.5)
    with pytest.raises(ValueError, match=r"constraints\['suspension_travel'\].*positive limit"):
        active_bound(late, 0.2, constraints={"suspension_travel": "passive"})
    with pytest.raises(ValueError, match=r"constraints\['suspension_travel'\].*positive limit"):
        mrcontrol.optimal_current(mrcontrol.mr_quarter_car(), late, 0.2, sample_time=0.01,
                                  constraints={"suspension_travel": "passive"})

"""metric_gradient's two modes, the mean over a batch, and tune by gradient over many roads."""

import numpy as np
import pytest

import mrcontrol
from mrcontrol import closed_loop, rms, simulate, simulate_batch, skyhook, tune
from mrcontrol.analysis import gradient as gradient_module
from mrcontrol.analysis.gradient import TracedResponse
from mrcontrol.studies.progress import finish

DAMPER = mrcontrol.paper.paper_damper()
STEP = mrcontrol.step(0.05, 0.05)
ROADS = [mrcontrol.bump(0.02, 0.05, 10.0, 0.05), mrcontrol.step(0.03, 0.1),
         mrcontrol.bump(0.04, 0.1, 10.0, 0.1)]
POINT = {"controller_c_sky": 3000.0, "plant_c_s": 900.0}
DURATION = 0.3

pytestmark = pytest.mark.jax


def _mean_rms(loop, roads, params, draws=None):
    values = {k: np.full(len(roads), v) for k, v in params.items()}
    values.update(draws or {})
    return float(np.mean(rms(simulate_batch(loop, roads, DURATION, params=values), "a_p")))


@pytest.fixture(scope="module")
def loop():
    pytest.importorskip("jax")
    return closed_loop(skyhook(), damper=DAMPER)


def test_forward_mode_agrees_with_central_differences(loop):
    value, gradient = mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT,
                                                mode="forward", return_value=True)
    assert value == pytest.approx(rms(simulate(loop, STEP, DURATION, params=POINT), "a_p"),
                                  rel=1e-12)
    for key, h in (("controller_c_sky", 1.0), ("plant_c_s", 0.5)):
        up, down = (rms(simulate(loop, STEP, DURATION, params={**POINT, key: POINT[key] + d}),
                        "a_p") for d in (h, -h))
        # the loop clips and switches (skyhook, damper branches), so central
        # differences over h carry an error of a few 1e-4 where the slope is small
        assert gradient[key] == pytest.approx((up - down) / (2 * h), rel=1e-3), key


@pytest.mark.slow
def test_reverse_mode_is_the_same_derivative(loop):
    forward = mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, mode="forward")
    reverse = mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, mode="reverse")
    for key in POINT:
        assert reverse[key] == pytest.approx(forward[key], rel=1e-9), key


def test_gradient_of_the_mean_over_roads_and_draws(loop):
    draws = {"plant_m_s": np.array([320.0, 350.0, 380.0])}
    params = {"controller_c_sky": 2500.0}
    value, gradient = mrcontrol.metric_gradient(loop, ROADS, DURATION, params=params,
                                                draws=draws, return_value=True)
    assert value == pytest.approx(_mean_rms(loop, ROADS, params, draws), rel=1e-12)
    h = 1.0
    central = (_mean_rms(loop, ROADS, {"controller_c_sky": 2500.0 + h}, draws)
               - _mean_rms(loop, ROADS, {"controller_c_sky": 2500.0 - h}, draws)) / (2 * h)
    assert gradient["controller_c_sky"] == pytest.approx(central, rel=1e-4)
    # the mean of the gradients on each scenario alone
    alone = [mrcontrol.metric_gradient(loop, road, DURATION, params=params,
                                       draws={"plant_m_s": draws["plant_m_s"][i:i + 1]})
             for i, road in enumerate(ROADS)]
    assert gradient["controller_c_sky"] == pytest.approx(
        np.mean([g["controller_c_sky"] for g in alone]), rel=1e-10)


@pytest.mark.slow
def test_a_callable_metric_reads_its_scenario_index(jax, loop):
    scale = np.array([1.0, 2.0, 4.0])

    def weighted(response):
        return jax.numpy.sqrt(jax.numpy.mean(response.outputs["a_p"] ** 2)) \
            * jax.numpy.asarray(scale)[response.scenario]

    params = {"controller_c_sky": 2500.0}
    value = mrcontrol.metric_gradient(loop, ROADS, DURATION, metric=weighted, params=params,
                                      return_value=True)[0]
    each = rms(simulate_batch(loop, ROADS, DURATION, params=params), "a_p")
    assert value == pytest.approx(np.mean(each * scale), rel=1e-12)


def test_bad_arguments_are_refused_before_compiling(loop):
    with pytest.raises(ValueError, match="mode"):
        mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, mode="sideways")
    with pytest.raises(ValueError, match="params\\['controller_c_sky'\\]"):
        mrcontrol.metric_gradient(loop, STEP, DURATION,
                                  params={"controller_c_sky": np.array([1.0, 2.0])})
    with pytest.raises(ValueError, match="draws"):
        mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT,
                                  draws={"plant_c_s": np.array([900.0])})
    with pytest.raises(TypeError, match="draws"):
        mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, draws=[1.0])
    with pytest.raises(TypeError, match="scenario"):
        TracedResponse(np.zeros(3), {"a_p": np.zeros(3)}, scenario=1.5)
    with pytest.raises(ValueError, match="scenario"):
        TracedResponse(np.zeros(3), {"a_p": np.zeros(3)}, scenario=-1)
    for flag in ("no", np.nan, [0], 1, None):      # a flag is a bool, not any truthy value
        with pytest.raises(TypeError, match="return_value must be True or False"):
            mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, return_value=flag)


def test_auxiliary_values_are_averaged_like_the_metric(loop):
    def metric(response):
        a_p, travel = (mrcontrol.metrics.get_metric(f"rms:{k}").traced(response.outputs)
                       for k in ("a_p", "suspension_travel"))
        return a_p, {"travel": travel, "twice": 2.0 * a_p}

    value, gradient, aux = mrcontrol.metric_gradient(
        loop, ROADS, DURATION, metric=metric, params=POINT, return_value=True, has_aux=True)
    plain = mrcontrol.metric_gradient(loop, ROADS, DURATION, metric="rms:a_p", params=POINT,
                                      return_value=True)
    assert value == pytest.approx(plain[0], rel=1e-12)
    assert gradient == pytest.approx(plain[1], rel=1e-12)
    batch = simulate_batch(loop, ROADS, DURATION,
                           params={k: np.full(len(ROADS), v) for k, v in POINT.items()})
    assert aux["travel"] == pytest.approx(np.mean(rms(batch, "suspension_travel")), rel=1e-10)
    assert aux["twice"] == pytest.approx(2.0 * value, rel=1e-12)
    reverse = mrcontrol.metric_gradient(loop, ROADS, DURATION, metric=metric, params=POINT,
                                        mode="reverse", has_aux=True)
    assert reverse[0] == pytest.approx(gradient, rel=1e-9)
    assert reverse[1] == pytest.approx(aux, rel=1e-12)
    with pytest.raises(ValueError, match="has_aux: a metric given by name"):
        mrcontrol.metric_gradient(loop, STEP, DURATION, params=POINT, has_aux=True)
    with pytest.raises(TypeError, match="has_aux must be True or False"):
        mrcontrol.metric_gradient(loop, STEP, DURATION, metric=metric, params=POINT,
                                  has_aux="yes")


def test_auxiliary_values_over_several_chunks_equal_one_chunk(loop):
    def metric(response):
        a_p = mrcontrol.metrics.get_metric("rms:a_p").traced(response.outputs)
        return a_p, {"square": a_p ** 2}

    one = mrcontrol.metric_gradient(loop, ROADS, DURATION, metric=metric, params=POINT,
                                    has_aux=True)
    before = set(gradient_module._CACHE)
    try:
        mrcontrol.config.set_defaults("engine", jax_chunk=2)    # 3 roads: chunks of 2 and 1
        chunked = mrcontrol.metric_gradient(loop, ROADS, DURATION, metric=metric,
                                            params=POINT, has_aux=True)
    finally:
        mrcontrol.config.reset_defaults()
    # (it did run in chunks: a gradient of 2-scenario chunks was compiled)
    assert [key[6] for key in set(gradient_module._CACHE) - before] == [2]
    assert chunked[0] == pytest.approx(one[0], rel=1e-12)
    assert chunked[1] == pytest.approx(one[1], rel=1e-12)


@pytest.mark.parametrize("returned, message", [
    (lambda a: a, "must return \\(value, aux\\)"),
    (lambda a: (a, [a]), "must return \\(value, aux\\)"),
    (lambda a: (a, {1: a}), "must return \\(value, aux\\)"),
    (lambda a: (a, {"twice": a * np.ones(2)}), "aux\\['twice'\\] must be a scalar"),
])
def test_a_has_aux_metric_must_return_a_value_and_a_dict_of_scalars(loop, returned, message):
    def metric(response):
        return returned(mrcontrol.metrics.get_metric("rms:a_p").traced(response.outputs))

    with pytest.raises(TypeError, match="has_aux: the metric" + ".*" + message):
        mrcontrol.metric_gradient(loop, STEP, DURATION, metric=metric, params=POINT,
                                  has_aux=True)


def test_tuning_by_gradient_reports_its_optimum_and_scales_its_tolerance():
    pytest.importorskip("jax")
    bounds = {"c_sky": (500.0, 8000.0)}
    found = {}
    for weight in (1.0, 1e-3):        # the stopping tolerance follows the objective's scale
        found[weight] = tune(skyhook(), bounds, STEP, DURATION, method="gradient",
                             maxiter=20, damper=DAMPER, weights={"rms:a_p": weight},
                             constrained=())
        result = found[weight]
        # the objective and ratios come from the optimiser's own last evaluation
        assert result.objective == pytest.approx(result.optimizer.fun, rel=1e-14)
        assert result.objective == pytest.approx(weight * result.ratios["rms:a_p"], rel=1e-12)
    assert found[1e-3].parameters["c_sky"] == pytest.approx(found[1.0].parameters["c_sky"],
                                                            rel=1e-3)
    assert found[1.0].optimizer.nit > 1
    # the same tune again reuses the compiled gradient (same objective and baselines)
    compiled = set(gradient_module._CACHE)     # (a new compilation would add a key)
    again = tune(skyhook(), bounds, STEP, DURATION, method="gradient", maxiter=20,
                 damper=DAMPER, weights={"rms:a_p": 1.0}, constrained=())
    assert set(gradient_module._CACHE) == compiled
    assert again.parameters == found[1.0].parameters


@pytest.mark.slow
def test_robust_tuning_by_gradient_is_no_worse_than_evolution():
    pytest.importorskip("jax")
    bounds = {"c_sky": (500.0, 8000.0)}
    draws = {"plant_m_s": np.array([320.0, 350.0, 380.0])}
    options = {"weights": {"rms:a_p": 1.0}, "constrained": ()}
    evolved = tune(skyhook(), bounds, ROADS, DURATION, maxiter=4, popsize=5, draws=draws,
                   damper=DAMPER, **options)
    found = tune(skyhook(), bounds, ROADS, DURATION, method="gradient", maxiter=20,
                 draws=draws, damper=DAMPER, **options)
    # the objective is the mean over the scenarios of each one's ratio to the passive car
    loop = closed_loop(skyhook(), damper=DAMPER)
    passive = rms(simulate_batch(closed_loop(None), ROADS, DURATION, params=draws), "a_p")
    tuned = rms(simulate_batch(loop, ROADS, DURATION,
                               params={**draws, "controller_c_sky": np.full(3, found.parameters[
                                   "c_sky"])}), "a_p")
    assert found.objective == pytest.approx(np.mean(tuned / passive), rel=1e-9)
    assert found.ratios["rms:a_p"] == pytest.approx(found.objective, rel=1e-12)
    assert found.objective <= evolved.objective + 1e-4      # (the stopping tolerance)


def test_tune_refuses_draws_that_do_not_match_the_roads():
    bounds = {"c_sky": (500.0, 8000.0)}
    with pytest.raises(ValueError, match="scenario"):
        tune(skyhook(), bounds, ROADS, DURATION, draws={"plant_m_s": np.array([300.0, 320.0])})
    with pytest.raises(ValueError, match="draws"):
        tune(skyhook(), bounds, ROADS, DURATION, draws={"plant_nothing": np.ones(3)})
    with pytest.raises(ValueError, match="road"):
        tune(skyhook(), bounds, [], DURATION)
    with pytest.raises(ValueError, match="tuned"):
        tune(skyhook(), bounds, ROADS, DURATION, draws={"controller_c_sky": np.ones(3)})


class _Bar:
    def __init__(self, total):
        self.total, self.n, self.closed = total, 0, False

    def update(self, n=1):
        self.n += n

    def close(self):
        self.closed = True


def test_finish_fills_a_bar_that_stopped_early():
    bar = _Bar(5)
    bar.update(4)
    finish(bar)
    assert bar.n == 5 and bar.closed
    full = _Bar(3)
    full.update(3)
    finish(full)
    assert full.n == 3


def test_tune_progress_bar_reaches_its_total(capsys):
    tune(skyhook(500.0), {"c_sky": (500.0, 8000.0)}, STEP, 0.1, maxiter=5, popsize=2,
         progress=True, engine="numpy")
    err = capsys.readouterr().err
    assert "5/5" in err

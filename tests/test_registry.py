"""The metric registry, and every metric on single and multi-trace responses."""

import pickle

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import (
    METRICS,
    evaluate_metric,
    evaluate_metrics,
    peak,
    register_metric,
    rms,
    weighted_rms,
)
from mrcontrol.metrics import Metric, get_metric, peak_reduction, rms_reduction, signal
from mrcontrol.model import OUTPUT_NAMES

SIGNALS = (*OUTPUT_NAMES, "F_MR")
TRACES = 3


def _batch(duration=4.0, dt=1e-3):
    """A multi-trace response with every plant signal and F_MR: smooth random signals."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    rng = np.random.default_rng(42)
    freqs = rng.uniform(0.5, 20.0, (len(SIGNALS), TRACES, 4, 1))
    amps = rng.uniform(0.1, 2.0, (len(SIGNALS), TRACES, 4, 1))
    y = np.sum(amps * np.sin(2 * np.pi * freqs * t + rng.uniform(0, 6, freqs.shape)), axis=2)
    y[SIGNALS.index("tyre_force")] *= 3000.0     # lifts off now and then
    y[SIGNALS.index("F_MR")] = 800.0 * y[SIGNALS.index("v_rel")]
    return control.TimeResponseData(t, y, output_labels=list(SIGNALS), multi_trace=True,
                                    issiso=False)


def _trace(batch, i):
    return control.TimeResponseData(batch.time, batch.y[:, i, :],
                                    output_labels=batch.output_labels, issiso=False)


BATCH = _batch()
NAMES = [n if not m.per_signal else f"{n}:{m.signal or 'a_s'}" for n, m in METRICS.items()]


@pytest.mark.parametrize("name", [*NAMES, "a_w", "vdv", "rms:tyre_force", "peak:F_MR"])
def test_every_metric_gives_one_value_per_trace(name):
    values = evaluate_metric(BATCH, name)
    assert isinstance(values, np.ndarray) and values.shape == (TRACES,)
    for i in range(TRACES):
        single = evaluate_metric(_trace(BATCH, i), name)
        assert isinstance(single, float)
        assert single == pytest.approx(values[i], rel=1e-12, abs=1e-15)


def test_metrics_of_the_batch_are_not_trivial():
    values = evaluate_metrics(BATCH, ["tyre_off_ground_time", "power", "a_w"])
    assert np.all(values["tyre_off_ground_time"] > 0) and np.all(values["power"] > 0)
    assert len(set(np.round(values["a_w"], 9))) == TRACES


def test_signal_rms_and_peak_of_multi_trace_responses():
    time, values = signal(BATCH, "a_p")
    assert time.shape == (4001,) and values.shape == (TRACES, 4001)
    np.testing.assert_array_equal(values[1], BATCH.y[SIGNALS.index("a_p"), 1])
    np.testing.assert_allclose(rms(BATCH, "a_p"), np.sqrt(np.mean(values**2, axis=1)))
    np.testing.assert_allclose(peak(BATCH, "a_p", t_range=(1.0, 2.0)),
                               np.max(np.abs(values[:, 1000:2001]), axis=1))
    # One output, several traces: y is stored as (n_traces, n_times).
    one = control.TimeResponseData(BATCH.time, BATCH.y[0], output_labels=["x_p"],
                                   multi_trace=True, issiso=False)
    assert one.ntraces == TRACES and rms(one).shape == (TRACES,)
    # States and inputs of a multi-trace response are found by name too.
    sim = control.TimeResponseData(BATCH.time, BATCH.y[:2], states=BATCH.y[2:4],
                                   inputs=BATCH.y[4], output_labels=["a", "b"],
                                   state_labels=["s1", "s2"], input_labels=["u"],
                                   multi_trace=True)
    np.testing.assert_array_equal(signal(sim, "s2")[1], BATCH.y[3])
    np.testing.assert_array_equal(signal(sim, "u")[1], BATCH.y[4])


def test_labels_units_and_defaults():
    assert get_metric("rms:a_p").unit == "m/s^2"
    assert get_metric("rms:a_p").label == "RMS of a_p"
    assert get_metric("peak:F_MR").unit == "N"
    assert get_metric("a_w").name == "a_w:a_p" and get_metric("a_w").unit == "m/s^2"
    assert get_metric("vdv:a_s").unit == "m/s^1.75"
    assert get_metric("tyre_load_ratio").unit == ""
    assert evaluate_metric(BATCH, "a_w")[0] == pytest.approx(
        weighted_rms(_trace(BATCH, 0), "a_p", "Wk"))
    assert evaluate_metric(BATCH, "rms:suspension_travel")[2] == pytest.approx(
        rms(_trace(BATCH, 2), "suspension_travel"))
    assert get_metric("rms:suspension_travel").signals == ("suspension_travel",)
    assert get_metric("power").signals == ("F_MR", "v_rel")
    metric = pickle.loads(pickle.dumps(get_metric("rms:a_p")))
    assert metric(BATCH)[0] == pytest.approx(rms(BATCH, "a_p")[0])


def test_unknown_and_malformed_names():
    with pytest.raises(ValueError, match="unknown metric 'comfort'; registered metrics are "
                                         ".*tyre_load_ratio.*rms:<signal>"):
        evaluate_metric(BATCH, "comfort")
    with pytest.raises(ValueError, match="unknown metric 'rmss:a_p'"):
        evaluate_metric(BATCH, "rmss:a_p")
    with pytest.raises(ValueError, match="'rms' needs a signal: use 'rms:<signal>'"):
        evaluate_metric(BATCH, "rms")
    with pytest.raises(ValueError, match="takes no signal"):
        evaluate_metric(BATCH, "power:a_p")
    with pytest.raises(ValueError, match="unknown signal 'zz'"):
        evaluate_metric(BATCH, "rms:zz")
    with pytest.raises(ValueError, match="unknown metric 'nope'"):
        evaluate_metrics(BATCH, ["a_w", "nope"])     # checked before any is evaluated


@pytest.fixture
def scratch_metric():
    yield "scratch_seat_peak_to_rms"
    METRICS.pop("scratch_seat_peak_to_rms", None)


def _seat_peak_to_rms(response):
    return peak(response, "a_p") / rms(response, "a_p")


def test_register_a_metric_in_one_call(scratch_metric):
    metric = register_metric(scratch_metric, _seat_peak_to_rms, label="seat peak / RMS")
    assert isinstance(metric, Metric) and scratch_metric in METRICS
    values = evaluate_metrics(BATCH, [scratch_metric, "rms:a_p"])
    assert list(values) == [scratch_metric, "rms:a_p"]
    np.testing.assert_allclose(values[scratch_metric], peak(BATCH, "a_p") / rms(BATCH, "a_p"))
    with pytest.raises(ValueError, match="registered already; pass replace=True"):
        register_metric(scratch_metric, _seat_peak_to_rms)
    register_metric(scratch_metric, _seat_peak_to_rms, unit="-", replace=True)
    assert METRICS[scratch_metric].unit == "-"
    with pytest.raises(ValueError, match="must be an identifier"):
        register_metric("bad:name", _seat_peak_to_rms)
    with pytest.raises(TypeError, match="callable"):
        register_metric("not_callable", 3.0)
    with pytest.raises(ValueError, match="default signal of a per-signal"):
        register_metric("sig", _seat_peak_to_rms, signal="a_p")
    with pytest.raises(ValueError, match="signals is for a metric that is not per-signal"):
        register_metric("sig", _seat_peak_to_rms, per_signal=True, signals=("a_p",))
    with pytest.raises(ValueError, match="reduction over time of a per-signal metric"):
        register_metric("sig", _seat_peak_to_rms, reduction=rms_reduction)


def test_one_name_per_quantity():
    for alias in ("travel_rms", "travel_peak", "force_peak", "suspension_travel",
                  "seat_acceleration"):
        with pytest.raises(ValueError, match=f"unknown metric '{alias}'; registered metrics "
                                             "are .*rms:<signal>"):
            get_metric(alias)
    with pytest.raises(ValueError, match="did you mean 'vdv'"):
        get_metric("vdw:a_p")


def test_reductions_evaluate_the_registry_metrics():
    # rms and peak of a response are their reductions applied to its samples.
    values = signal(BATCH, "suspension_travel")[1]
    np.testing.assert_array_equal(get_metric("rms:suspension_travel").traced(
        {"suspension_travel": values}), rms(BATCH, "suspension_travel"))
    np.testing.assert_array_equal(get_metric("peak:F_MR").traced({"F_MR": signal(
        BATCH, "F_MR")[1]}), peak(BATCH, "F_MR"))
    assert rms_reduction(np.array([3.0, -4.0])) == pytest.approx(np.sqrt(12.5), rel=1e-15)
    assert peak_reduction(np.array([3.0, -4.0])) == 4.0
    assert [n for n, m in METRICS.items() if m.reduction is not None] == ["rms", "peak"]
    with pytest.raises(ValueError, match="cannot be traced; traceable metrics are "
                                         "rms:<signal>, peak:<signal>"):
        get_metric("a_w").traced({"a_p": values})
    with pytest.raises(ValueError, match="reads 'a_p', which is not among the outputs x_p"):
        get_metric("rms:a_p").traced({"x_p": values})


def test_reductions_trace_with_jax(jax):
    jnp = jax.numpy
    with jax.enable_x64(True):
        samples = np.array([[0.5, -2.0, 1.0, 0.25], [0.0, 0.0, 0.0, 0.0]])
        traced = jax.jit(rms_reduction)(jnp.asarray(samples))
        np.testing.assert_allclose(np.asarray(traced), rms_reduction(samples), rtol=1e-15)
        # d rms / d x_k = x_k / (n rms): the gradient through the peak scaling is exact.
        row = jnp.asarray(samples[0])
        grad = jax.grad(rms_reduction)(row)
        np.testing.assert_allclose(np.asarray(grad),
                                   samples[0] / (4 * rms_reduction(samples[0])), rtol=1e-12)
        grad = jax.grad(peak_reduction)(row)
        np.testing.assert_array_equal(np.asarray(grad), [0.0, -1.0, 0.0, 0.0])


def test_metric_gradient_takes_registry_names(jax):
    from mrcontrol.analysis import metric_gradient

    loop = mrcontrol.closed_loop("skyhook")
    road = mrcontrol.step(0.05, 0.05)
    value = metric_gradient(loop, road, 0.3, metric="peak:suspension_travel",
                            params={"controller_c_sky": 3000.0}, return_value=True)[0]
    assert value == pytest.approx(peak(mrcontrol.simulate(loop, road, 0.3, engine="jax"),
                                       "suspension_travel"), rel=1e-12)
    for metric, message in [("a_w", "cannot be traced by JAX; traceable metrics are "
                                    "rms:<signal>, peak:<signal>"),
                            ("rsm:a_p", "unknown metric 'rsm:a_p'.*did you mean 'rms'"),
                            ("rms:a_q", "has no output 'a_q'; its outputs are x_p"),
                            ("travel_rms", "unknown metric 'travel_rms'")]:
        with pytest.raises(ValueError, match=message):
            metric_gradient(loop, road, 0.3, metric=metric, params={"controller_c_sky": 1.0})
    with pytest.raises(TypeError, match="traceable metric name"):
        metric_gradient(loop, road, 0.3, metric=("rms", "a_p"),
                        params={"controller_c_sky": 1.0})

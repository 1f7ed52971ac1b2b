"""ISO 2631-1 weightings, comfort measures and road-holding measures."""

import math
import warnings

import control
import numpy as np
import pytest
import scipy.signal

import mrcontrol
from mrcontrol import (
    QuarterCarParams,
    bump,
    crest_factor,
    mtvv,
    quarter_car,
    simulate,
    tyre_load_ratio,
    vdv,
    weighted_rms,
)
from mrcontrol.metrics import (
    COMFORT_REACTIONS,
    apply_weighting,
    comfort_reaction,
    damper_power,
    iso2631_weighting,
    running_rms,
    static_tyre_load,
    tyre_off_ground_time,
)
from mrcontrol.metrics.weighting import _weighting_sos

# ISO 2631-1:1997 Table 3, weighting factors x 1000 at the nominal one-third-octave
# frequencies, as transcribed in public code (Wk and Wd 0.1-400 Hz, Wf 0.02-4 Hz; the
# 0.5-80 Hz part of Wk also in several other transcriptions, and domain.md section 5).
BANDS = [0.02, 0.025, 0.0315, 0.04, 0.05, 0.063, 0.08, 0.1, 0.125, 0.16, 0.2, 0.25, 0.315,
         0.4, 0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25,
         31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315, 400]
TABLE = {
    "Wk": (7, [31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531, 631,
               804, 967, 1039, 1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132,
               88.7, 54.0, 28.5, 15.2, 7.90, 3.98, 1.95]),
    # Wd at 10 Hz: transcriptions print 212 or 201. The ISO 8041 definition gives 201.7, and
    # the neighbours (253 at 8 Hz, 161 at 12.5 Hz) have the geometric mean 201.8: 212 reads
    # as a misprint, and 201.7 is used here.
    "Wd": (7, [62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992, 1011, 1008, 968, 890, 776,
               642, 512, 409, 323, 253, 201.7, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5,
               21.1, 14.1, 8.63, 4.55, 2.43, 1.26, 0.64, 0.31]),
    "Wf": (0, [24.2, 37.7, 59.7, 97.1, 157, 267, 461, 695, 895, 1006, 992, 854, 619, 384, 224,
               116, 53.0, 23.5, 9.98, 3.77, 1.55, 0.64, 0.25, 0.097]),
}
CASES = [(kind, BANDS[first + i], v / 1000) for kind, (first, values) in TABLE.items()
         for i, v in enumerate(values)]


def _magnitude(system, f):
    return abs(complex(system(2j * np.pi * f)))


@pytest.mark.parametrize("kind,f,expected", CASES)
def test_weighting_magnitude_matches_the_standards_table(kind, f, expected):
    # The table is printed to 3 significant figures: the definition meets it within 1 %.
    assert _magnitude(iso2631_weighting(kind), f) == pytest.approx(expected, rel=0.01)


def test_weighting_check_values_and_signal_names():
    wk = iso2631_weighting("Wk")
    for f, expected in [(1, 0.482), (4, 0.967), (6.3, 1.054), (16, 0.768)]:
        assert _magnitude(wk, f) == pytest.approx(expected, rel=0.02)
    assert isinstance(wk, control.TransferFunction)
    assert (wk.input_labels, wk.output_labels, wk.name) == (["a"], ["a_w"], "Wk")
    # Without band limiting the a-v transition and step remain: Wk tends to 0.5 at DC.
    assert _magnitude(iso2631_weighting("Wk", band_limited=False), 1e-3) == pytest.approx(
        (2.37 / 3.35) ** 2, rel=1e-4)
    assert _magnitude(wk, 1e-3) < 1e-4        # the 0.4 Hz high-pass
    with pytest.raises(ValueError, match="weighting must be one of 'Wk', 'Wd', 'Wf'"):
        iso2631_weighting("Wb")


def _sines(frequencies, duration=12.0, dt=1e-3):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    y = np.sin(2 * np.pi * np.asarray(frequencies)[:, None] * t)
    return control.TimeResponseData(t, y[None], output_labels=["a_p"], issiso=False)


@pytest.mark.parametrize("kind", ["Wk", "Wd"])
def test_weighting_a_time_history_gives_the_tabulated_gain(kind):
    # Steady-state RMS ratio of sines (one trace each, one call) after the start-up
    # transient: the discretised filter at 1 kHz meets the table within 2 % to 80 Hz.
    first, values = TABLE[kind]
    chosen = [(f, v / 1000) for f, v in zip(BANDS[first:], values) if 0.5 <= f <= 80]
    freqs = np.array([f for f, _ in chosen])
    gains = weighted_rms(_sines(freqs), "a_p", kind, discard=6.0) * math.sqrt(2)
    np.testing.assert_allclose(gains, [v for _, v in chosen], rtol=0.02)


def test_wf_weights_a_slow_sine():
    t = np.arange(0, 80.0, 0.01)
    a = np.sin(2 * np.pi * 0.16 * t)
    gain = weighted_rms(a, weighting="Wf", dt=0.01, discard=40.0) * math.sqrt(2)
    assert gain == pytest.approx(1.006, rel=0.02)


def test_discretisation_accuracy_and_sampling_checks():
    # At 1 kHz the prewarped bilinear filter is within 1.5 % of the definition to 80 Hz.
    f = np.geomspace(0.5, 80, 30)
    _, h = scipy.signal.sosfreqz(_weighting_sos("Wk", 1000.0), worN=f, fs=1000.0)
    exact = np.abs(iso2631_weighting("Wk")(2j * np.pi * f))
    assert np.max(np.abs(np.abs(h) / exact - 1)) < 0.015
    a = np.zeros(3000)
    with pytest.raises(ValueError, match="sampling too coarse.*above 200 Hz"):
        apply_weighting(a, weighting="Wk", dt=0.006)
    with pytest.warns(UserWarning, match="sampling too coarse.*deviates"):
        apply_weighting(a, weighting="Wk", dt=0.002)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        apply_weighting(a, weighting="Wk", dt=1e-3)


def test_weighting_errors():
    with pytest.raises(ValueError, match="shorter than weighting Wk needs: at least 2.5 s"):
        apply_weighting(np.zeros(2000), weighting="Wk", dt=1e-3)
    with pytest.raises(ValueError, match="at least 12.5 s"):
        apply_weighting(np.zeros(1000), weighting="Wf", dt=0.01)
    with pytest.raises(ValueError, match="weighting must be one of"):
        apply_weighting(np.zeros(3000), weighting="wk", dt=1e-3)
    with pytest.raises(ValueError, match="dt .* is required"):
        apply_weighting(np.zeros(3000))
    t = np.sort(np.random.default_rng(0).uniform(0, 3, 3000))
    resp = control.TimeResponseData(t, np.zeros_like(t), output_labels=["a_p"], issiso=False)
    with pytest.raises(ValueError, match="uniformly sampled"):
        apply_weighting(resp, "a_p")
    with pytest.raises(ValueError, match="leaves no sample"):
        apply_weighting(np.zeros(3000), weighting=None, dt=1e-3, discard=5.0)


def test_start_up_transient_is_discarded():
    # The filter starts at rest: a sine switched on at t = 0 has a transient, gone
    # after a few seconds (the 0.4 Hz high-pass decays as exp(-1.78 t)).
    t, y = apply_weighting(np.sin(2 * np.pi * 1.0 * np.arange(10001) * 1e-3), dt=1e-3,
                           discard=4.0)
    assert t[0] == pytest.approx(4.0) and t.size == 6001
    assert np.sqrt(np.mean(y**2)) * math.sqrt(2) == pytest.approx(0.482, rel=0.01)


def test_vdv_and_mtvv_of_a_sine_match_their_closed_forms():
    dt, amplitude, f = 1e-3, 1.7, 5.0
    t = np.arange(8001) * dt                    # T = 8 s, 40 periods
    a = amplitude * np.sin(2 * np.pi * f * t)
    # Unweighted: VDV = A (3T/8)^(1/4); the trapezoidal rule is exact for the sine.
    assert vdv(a, weighting=None, dt=dt) == pytest.approx(amplitude * (3 * 8 / 8) ** 0.25,
                                                          rel=1e-9)
    # A 1 s window holds 5 periods: the running RMS is A/sqrt(2) at every time.
    times, values = running_rms(a, weighting=None, dt=dt)
    assert times[0] == pytest.approx(0.999) and times[-1] == pytest.approx(8.0)
    np.testing.assert_allclose(values, amplitude / math.sqrt(2), rtol=1e-9)
    assert mtvv(a, weighting=None, dt=dt) == pytest.approx(amplitude / math.sqrt(2), rel=1e-9)
    # The RMS is the mean of the 8001 samples (as rms()), the end ones zero: bias 1/16000.
    assert crest_factor(a, weighting=None, dt=dt) == pytest.approx(math.sqrt(2), rel=1e-4)
    # Off a whole number of periods the window mean of sin^2 deviates by at most
    # 1 / (4 pi f tau): MTVV <= A sqrt(1/2 + 1/(4 pi f tau)).
    b = amplitude * np.sin(2 * np.pi * 1.3 * t)
    assert amplitude / math.sqrt(2) <= mtvv(b, weighting=None, dt=dt) <= amplitude * math.sqrt(
        0.5 + 1 / (4 * math.pi * 1.3))


def test_weighted_vdv_and_a_w_of_a_sine():
    dt, f = 1e-3, 4.0
    t = np.arange(12001) * dt
    a = 2.0 * np.sin(2 * np.pi * f * t)
    gain = 0.9672          # |Wk| at 4 Hz, from the definition
    kept = 12.0 - 4.0
    assert vdv(a, weighting="Wk", dt=dt, discard=4.0) == pytest.approx(
        gain * 2.0 * (3 * kept / 8) ** 0.25, rel=2e-3)
    assert weighted_rms(a, weighting="Wk", dt=dt, discard=4.0) == pytest.approx(
        gain * 2.0 / math.sqrt(2), rel=2e-3)
    assert mtvv(a, weighting="Wk", dt=dt, discard=4.0) == pytest.approx(
        gain * 2.0 / math.sqrt(2), rel=2e-3)


def test_measures_of_a_multi_trace_response():
    resp = _sines([1.0, 4.0, 16.0])
    values = weighted_rms(resp, "a_p", discard=6.0)
    assert values.shape == (3,)
    np.testing.assert_allclose(values * math.sqrt(2), [0.482, 0.967, 0.768], rtol=0.02)
    single = control.TimeResponseData(resp.time, resp.y[0, 1], output_labels=["a_p"],
                                      issiso=False)
    assert isinstance(vdv(single, "a_p"), float)
    assert vdv(resp, "a_p")[1] == pytest.approx(vdv(single, "a_p"), rel=1e-12)
    times, running = running_rms(resp, "a_p")
    assert running.shape == (3, times.size)


@pytest.mark.parametrize("a_w,labels", [
    (0.0, ("not uncomfortable",)),
    (0.3149, ("not uncomfortable",)),
    (0.315, ("a little uncomfortable",)),
    (0.55, ("a little uncomfortable", "fairly uncomfortable")),
    (0.63, ("fairly uncomfortable",)),
    (0.9, ("fairly uncomfortable", "uncomfortable")),
    (1.3, ("uncomfortable", "very uncomfortable")),
    (2.2, ("very uncomfortable", "extremely uncomfortable")),
    (7.0, ("extremely uncomfortable",)),
])
def test_comfort_reaction_bands(a_w, labels):
    assert comfort_reaction(a_w) == labels


def test_comfort_reaction_arrays_and_errors():
    assert comfort_reaction(np.array([0.1, 3.0])) == [("not uncomfortable",),
                                                      ("extremely uncomfortable",)]
    assert len(COMFORT_REACTIONS) == 6
    with pytest.raises(ValueError, match="a_w must be >= 0"):
        comfort_reaction(-0.1)
    with pytest.raises(ValueError, match="a_w must be finite"):
        comfort_reaction(np.nan)
    with pytest.raises(TypeError, match="a_w"):
        comfort_reaction("high")


def _response(t, **signals):
    return control.TimeResponseData(t, np.array(list(signals.values())),
                                    output_labels=list(signals), issiso=False)


def test_tyre_off_ground_time_interpolates_crossings():
    load = 1000.0
    t = np.arange(1001) * 1e-3
    # Off the ground where 1.5 sin(2 pi t) >= 2/3, i.e. for (pi - 2 asin(2/3)) / (2 pi) s.
    resp = _response(t, tyre_force=-1.5 * load * np.sin(2 * np.pi * t))
    exact = (math.pi - 2 * math.asin(2 / 3)) / (2 * math.pi)
    assert tyre_off_ground_time(resp, static_load=load) == pytest.approx(exact, abs=1e-6)
    assert tyre_off_ground_time(resp, static_load=2 * load) == 0.0


def test_lift_off_on_the_default_bump():
    # The passive car on the default bump: the dynamic tyre force reaches -4696 N against
    # the -4315 N static load, for about 25 ms (issue 10).
    resp = simulate(quarter_car(), bump(), 1.5)
    assert np.min(resp.outputs["tyre_force"]) == pytest.approx(-4696, abs=5)
    assert tyre_off_ground_time(resp) == pytest.approx(0.0254, abs=0.002)
    assert tyre_load_ratio(resp) > 0.1


def test_tyre_load_ratio_and_static_load():
    t = np.arange(1001) * 1e-3
    resp = _response(t, tyre_force=500.0 * np.sin(2 * np.pi * 5 * t))
    default = QuarterCarParams().static_load
    assert static_tyre_load() == pytest.approx(440 * 9.80665)
    assert tyre_load_ratio(resp) == pytest.approx(500 / math.sqrt(2) / default, rel=1e-3)
    light = QuarterCarParams(m_s=250.0)
    assert tyre_load_ratio(resp, car=light) == pytest.approx(
        500 / math.sqrt(2) / light.static_load, rel=1e-3)
    # the plant's declared masses by name, over the car's
    assert tyre_load_ratio(resp, params={"plant_m_s": 250.0}) == tyre_load_ratio(resp, car=light)
    assert static_tyre_load(light, params={"plant_m_s": 350.0}) == default
    assert tyre_load_ratio(resp, static_load=1000.0) == pytest.approx(0.3536, rel=1e-3)
    with pytest.raises(ValueError, match="not both"):
        tyre_load_ratio(resp, car=light, static_load=1000.0)
    with pytest.raises(ValueError, match="static_load must be > 0"):
        tyre_load_ratio(resp, static_load=0.0)
    with pytest.raises(TypeError, match="QuarterCarParams"):
        static_tyre_load({"m_s": 250.0})
    with pytest.raises(ValueError, match=r"params\['plant_m_us'\] must be > 0"):
        static_tyre_load(params={"plant_m_us": 0.0})


@pytest.mark.slow
def test_the_static_load_follows_the_masses_a_response_was_simulated_with():
    # A batch over the body mass: each trace's tyre metrics use its own static load.
    loop = mrcontrol.closed_loop("skyhook")
    masses = [300.0, 400.0]
    road = bump(t0=0.05)                # over by 0.25 s; the wheel lands again by 0.6 s
    batch = mrcontrol.simulate_batch(loop, road, 0.6, params={"plant_m_s": masses},
                                     engine="numpy")
    for k, m_s in enumerate(masses):
        one = mrcontrol.simulate(loop, road, 0.6, params={"plant_m_s": m_s}, engine="numpy")
        load = QuarterCarParams(m_s=m_s).static_load
        assert tyre_load_ratio(batch)[k] == pytest.approx(
            tyre_load_ratio(one, static_load=load), rel=1e-12)
        assert tyre_off_ground_time(batch)[k] == pytest.approx(
            tyre_off_ground_time(one, static_load=load), rel=1e-12)
    assert tyre_off_ground_time(batch)[0] > tyre_off_ground_time(batch)[1] > 0


def test_damper_power_of_a_viscous_damper():
    t = np.arange(2001) * 1e-3
    v = 0.3 * np.sin(2 * np.pi * 3 * t)
    resp = _response(t, F_MR=1500.0 * v, v_rel=v)
    assert damper_power(resp) == pytest.approx(1500 * 0.3**2 / 2, rel=1e-3)
    with pytest.raises(ValueError, match="unknown signal 'F_MR'"):
        damper_power(_response(t, v_rel=v))


# --- no NaN or infinity from finite input: powers of the samples are taken scaled ---------

def _sine(amplitude, seconds=4.0, dt=1e-3, frequency=3.0):
    return amplitude * np.sin(2 * np.pi * frequency * np.arange(round(seconds / dt)) * dt)


@pytest.mark.parametrize("measure", [weighted_rms, vdv, mtvv, crest_factor])
@pytest.mark.parametrize("weighting", ["Wk", None])
def test_comfort_measures_scale_with_huge_and_tiny_samples(measure, weighting):
    # Every measure but the crest factor is homogeneous of degree 1 in the samples, so
    # 1e160 and 1e-160 times a sine give 1e160 and 1e-160 times its value, to rounding
    # (the weighting filter runs on the samples divided by their peak; its states are
    # the same numbers).
    reference = measure(_sine(1.0), weighting=weighting, dt=1e-3)
    degree = 0 if measure is crest_factor else 1
    for scale in (1e160, 1e-160, 1e300):
        value = measure(_sine(scale), weighting=weighting, dt=1e-3)
        assert math.isfinite(value)
        assert value == pytest.approx(reference * scale**degree, rel=1e-12)


def test_running_rms_of_huge_samples():
    time, level = running_rms(_sine(1e200), weighting=None, dt=1e-3)
    assert np.all(np.isfinite(level)) and level.max() == pytest.approx(1e200 / math.sqrt(2),
                                                                       rel=1e-3)


def test_vdv_beyond_the_float_range_is_refused():
    # A sine of 1e308 for 40 s has a VDV of 1e308 (3 * 40 / 8)^(1/4) ~ 2e308: not a float.
    with pytest.raises(ValueError, match="VDV .*overflows the float range"):
        vdv(_sine(1e308, seconds=40.0), weighting=None, dt=1e-3)


def test_crest_factor_is_at_least_one_and_refuses_a_zero_signal():
    # A constant is its own RMS: 1, not below it by rounding.
    assert crest_factor(np.full(4000, 0.1), weighting=None, dt=1e-3) >= 1.0
    assert crest_factor(np.full(4000, 0.1), weighting=None, dt=1e-3) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="identically zero; it has no crest factor"):
        crest_factor(np.zeros(4000), dt=1e-3)
    batch = control.TimeResponseData(np.arange(4000) * 1e-3,
                                     np.stack([_sine(1.0), np.zeros(4000)])[np.newaxis],
                                     output_labels=["a_p"], issiso=False)
    with pytest.raises(ValueError, match=r"\(trace 1\) is identically zero"):
        crest_factor(batch, "a_p")


def test_a_sample_period_beyond_the_float_range_is_refused():
    with pytest.raises(ValueError, match="longer than the float range"):
        vdv(np.ones(10), weighting=None, dt=1e308)     # 9e308 s to the last sample


def test_tyre_load_ratio_refuses_a_load_too_small_for_the_ratio():
    resp = control.TimeResponseData(np.arange(3.0), [1.0, -1.0, 1.0],
                                    output_labels=["tyre_force"], issiso=False)
    assert tyre_load_ratio(resp, static_load=2.0) == pytest.approx(0.5)
    for load in (1e-310, 5e-324):
        with pytest.raises(ValueError, match="static load .* too small .* overflows"):
            tyre_load_ratio(resp, static_load=load)
    # Masses that round to a zero load (to 1e-9 N) keep their exact, positive load.
    tiny = {"plant_m_p": 1e-12, "plant_m_s": 1e-12, "plant_m_us": 1e-12}
    assert static_tyre_load(params=tiny) == pytest.approx(3e-12 * 9.81, rel=1e-3)
    assert static_tyre_load(params=tiny) > 0


def test_tyre_off_ground_time_near_the_float_limit():
    # Force and load near 1.8e308: their sum would overflow; the crossing shares are
    # those of the halved values, exact.
    t = np.array([0.0, 1.0, 2.0])
    resp = control.TimeResponseData(t, [1.7e308, -1.7e308, 0.0], output_labels=["tyre_force"],
                                    issiso=False)
    # lift -(F + L) = [-2.7, 0.7, -1.0] e308: 0.7 / 3.4 of the first step, 0.7 / 1.7 of the
    # second.
    assert tyre_off_ground_time(resp, static_load=1e308) == pytest.approx(0.7 / 3.4 + 0.7 / 1.7)


def test_damper_power_of_huge_and_tiny_signals():
    t = np.arange(5.0)
    def power(force, velocity):
        return damper_power(control.TimeResponseData(
            t, np.vstack([force * np.ones(5), velocity * np.sin(t)]),
            output_labels=["F_MR", "v_rel"], issiso=False))
    reference = power(1.0, 1.0)
    assert power(1e200, 1e-200) == pytest.approx(reference, rel=1e-12)
    assert power(1e-150, 1e-150) == pytest.approx(reference * 1e-300, rel=1e-12)
    with pytest.raises(ValueError, match="overflows the float range"):
        power(1e200, 1e200)


def test_a_weighted_signal_beyond_the_float_range_is_refused():
    # Wk amplifies 6.2 Hz by 1.054: a 1.75e308 sine there weights to 1.84e308, not a float.
    t = np.arange(4000) * 1e-3
    with pytest.raises(ValueError, match="Wk-weighted signal overflows the float range"):
        apply_weighting(1.75e308 * np.sin(2 * np.pi * 6.18 * t), dt=1e-3)

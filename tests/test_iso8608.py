"""ISO 8608 random roads and measured profiles."""

import math
import pickle
import time

import numpy as np
import pytest

from mrcontrol import iso8608_road, measured_road
from mrcontrol.roads import ISO8608_CLASSES, iso8608_psd

OCTAVES = [(0.05, 0.1), (0.1, 0.2), (0.2, 0.4), (0.4, 0.8), (0.8, 1.6), (1.0, 2.0)]


def _band_powers(heights, dx, bands):
    """Variance of a periodic profile in each band (cycles/m), from its periodogram.

    One-sided periodogram ``G_k = 2 |X_k|^2 dx / N`` on ``n_k = k / (N dx)``; each bin's
    power is spread evenly over ``n_k +/- dn/2`` and cut at the band edges.
    """
    count = heights.size
    spectrum = np.fft.rfft(heights)
    density = 2.0 * np.abs(spectrum) ** 2 * dx / count
    density[0] = 0.0
    dn = 1.0 / (count * dx)
    n = np.arange(spectrum.size) * dn
    return [float(np.sum(density * np.clip(
        np.minimum(n + dn / 2, high) - np.maximum(n - dn / 2, low), 0.0, None)))
        for low, high in bands]


def _target(road_class, low, high):
    # Integral of G_d(n0) (n/n0)^-2 over [low, high].
    return ISO8608_CLASSES[road_class] * 0.1**2 * (1 / low - 1 / high)


@pytest.mark.parametrize("road_class", list("ABCDEFGH"))
@pytest.mark.parametrize("speed,length", [(20.0, 400.0), (7.3, 250.0)])
def test_psd_matches_the_class_per_octave_band(road_class, speed, length):
    # road(t) sampled in time (2^15 samples over one period of the road, not the
    # generator's grid), averaged over three seeds: within 10 % of G_d per octave over
    # 0.05-2 cycles/m (measured: within 0.7 %; the top band loses to the interpolation).
    count = 2**15
    t = np.arange(count) * (length / speed / count)
    estimates = np.mean([_band_powers(iso8608_road(road_class, speed, length, seed=s)(t),
                                      length / count, OCTAVES) for s in range(3)], axis=0)
    targets = np.array([_target(road_class, lo, hi) for lo, hi in OCTAVES])
    np.testing.assert_allclose(estimates / targets, 1.0, atol=0.10)
    np.testing.assert_allclose(estimates / targets, 1.0, atol=0.01)   # the measured margin


def test_variance_is_the_integral_of_the_psd_over_the_band():
    road = iso8608_road("D", 15.0, 500.0, seed=3, n_min=0.05, n_max=2.0)
    # 4096 points over the period sum the 1000 harmonics' squares exactly.
    x = np.arange(4096) * (500.0 / 4096)
    assert np.var(road.profile(x)) == pytest.approx(_target("D", 0.05, 2.0), rel=1e-6)


def test_seeded_determinism():
    t = np.linspace(0.0, 20.0, 4001)
    a, b = iso8608_road("C", 20.0, 400.0, seed=7), iso8608_road("C", 20.0, 400.0, seed=7)
    np.testing.assert_array_equal(a(t), b(t))
    other = iso8608_road("C", 20.0, 400.0, seed=8)(t)
    assert np.corrcoef(a(t), other)[0, 1] < 0.5
    assert np.sqrt(np.mean((a(t) - other) ** 2)) > 0.5 * np.std(other)
    # A Generator works as seed as well, and unseeded roads differ from each other.
    np.testing.assert_array_equal(
        iso8608_road("C", 20.0, 400.0, seed=np.random.default_rng(7))(t), a(t))
    assert not np.array_equal(iso8608_road("C", 20.0, 400.0)(t), iso8608_road("C", 20.0, 400.0)(t))


def test_road_is_spatial_periodic_picklable_and_starts_at_zero():
    road = iso8608_road("B", 10.0, 100.0, seed=2)
    assert road(0.0) == 0.0 and road.breakpoints == ()
    # Defined in space: twice the speed meets the same heights in half the time.
    fast = iso8608_road("B", 20.0, 100.0, seed=2)
    t = np.linspace(0.0, 5.0, 1001)
    np.testing.assert_allclose(fast(t / 2), road(t), atol=1e-15)
    np.testing.assert_allclose(road(t + 10.0), road(t), atol=1e-12)   # repeats every 100 m
    # Linear interpolation of the grid vs the exact sum: within 1 % of the RMS height.
    x = 10.0 * t
    assert np.max(np.abs(road(t) - road.profile(x))) < 0.01 * np.std(road.profile(x))
    copy = pickle.loads(pickle.dumps(road))
    np.testing.assert_array_equal(copy(t), road(t))
    assert len(pickle.dumps(road)) < 20_000      # the grid is rebuilt, not shipped
    assert "iso8608_road('B'" in repr(road)


def test_evaluation_is_fast():
    # The engine evaluates each road once on tens of thousands of times: milliseconds.
    road = iso8608_road("C", 20.0, 400.0, seed=0)
    t = np.arange(40_000) * 5e-4
    start = time.perf_counter()
    road(t)
    assert time.perf_counter() - start < 0.1


def test_psd_function():
    assert iso8608_psd("A", 0.1) == pytest.approx(16e-6)
    assert iso8608_psd("h", 0.2) == pytest.approx(262144e-6 / 4)
    assert iso8608_psd(road_class="B", n=0.1) == pytest.approx(64e-6)
    np.testing.assert_allclose(iso8608_psd("C", [0.1, 1.0]), [256e-6, 2.56e-6])
    with pytest.raises(ValueError, match="n must be > 0"):
        iso8608_psd("C", 0.0)


@pytest.mark.parametrize("args", [(0.1, "C"), (0.1,), (np.array([0.1, 1.0]), "C"),
                                  (1.0, 2.0)])
def test_psd_old_argument_order_is_refused(args):
    # iso8608_psd(n, road_class) was the former order: never a silently wrong value.
    with pytest.raises(TypeError, match=r"road class first.*iso8608_psd\(road_class, n\)"):
        iso8608_psd(*args)
    with pytest.raises(TypeError, match="n .* is required"):
        iso8608_psd("C")


def test_psd_beyond_the_float_range_is_refused():
    # G_d(1e-300) = 2.56e-4 * 1e598 overflows; the message says where the range ends.
    lowest = 0.1 * math.sqrt(256e-6 / np.finfo(float).max)
    with pytest.raises(ValueError, match=f"below n = {lowest:.3g}"):
        iso8608_psd("C", 1e-300)
    assert math.isfinite(iso8608_psd("C", 1.01 * lowest))
    assert iso8608_psd("C", 1e300) == 0.0             # underflows to its limit, 0
    with pytest.raises(ValueError, match="beyond the float range"):
        iso8608_psd("A", 1e-3, waviness=200.0)


@pytest.mark.parametrize("args,kwargs,error,match", [
    (("I", 20.0, 100.0), {}, ValueError, "road_class must be one of 'A', .*'H'"),
    ((3, 20.0, 100.0), {}, ValueError, "road_class"),
    (("C", 0.0, 100.0), {}, ValueError, "speed must be > 0"),
    (("C", -5.0, 100.0), {}, ValueError, "speed must be > 0"),
    (("C", "fast", 100.0), {}, TypeError, "speed must be a real number"),
    (("C", 20.0, 0.0), {}, ValueError, "length must be > 0"),
    (("C", 20.0, -1.0), {}, ValueError, "length must be > 0"),
    (("C", 20.0, np.inf), {}, ValueError, "length must be finite"),
    (("C", 20.0, 100.0), {"n_min": 3.0}, ValueError, "n_min must be in"),
    (("C", 20.0, 0.1), {"n_max": 2.0, "n_min": 1.0}, ValueError, "holds no harmonic"),
])
def test_iso_road_rejects_bad_input(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        iso8608_road(*args, **kwargs)


def test_measured_road():
    road = measured_road([1.0, 2.0, 4.0], [0.0, 0.02, -0.02], speed=2.0)
    # The tyre starts at the first distance; linear between samples, ends held.
    assert road(0.0) == 0.0 and road(0.25) == pytest.approx(0.01)
    assert road(1.0) == pytest.approx(0.0) and road(10.0) == pytest.approx(-0.02)
    assert road.max_step == pytest.approx(0.75)
    copy = pickle.loads(pickle.dumps(road))
    assert copy(0.25) == road(0.25)


@pytest.mark.parametrize("distance,height,speed,error,match", [
    ([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], 10.0, ValueError,
     r"distance must be strictly increasing; distance\[2\] = 1.0 follows 1.0"),
    ([0.0, 2.0, 1.0], [0.0, 0.0, 0.0], 10.0, ValueError, "strictly increasing"),
    ([0.0, 1.0, 2.0], [0.0, np.nan, 0.0], 10.0, ValueError, "height must be finite"),
    ([0.0, np.nan, 2.0], [0.0, 0.0, 0.0], 10.0, ValueError, "distance must be finite"),
    ([0.0, 1.0], [0.0, 0.0, 0.0], 10.0, ValueError, "shape of distance"),
    ([0.0], [0.0], 10.0, ValueError, "at least two samples"),
    ([0.0, 1.0], [0.0, 0.0], 0.0, ValueError, "speed must be > 0"),
    (["a", "b"], [0.0, 0.0], 1.0, TypeError, "distance"),
])
def test_measured_road_rejects_bad_input(distance, height, speed, error, match):
    with pytest.raises(error, match=match):
        measured_road(distance, height, speed)


def test_a_road_whose_spectrum_leaves_the_float_range_is_refused():
    # w = 10 down to n = 5e-301 cycles/m: G_d there is ~1e3000, its amplitude not a float.
    with pytest.raises(ValueError, match="beyond the float range at the road's lowest"):
        iso8608_road("C", 20.0, 1e300, n_min=0.0, n_max=1e-295, waviness=10.0)

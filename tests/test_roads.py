import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrcontrol import Road, bump, chirp_road, iso8608_road, measured_road, pothole, sine_road, step
from mrcontrol.roads import bump_train


def test_step_values_and_breakpoints():
    road = step(0.1, 0.5)
    assert road.breakpoints == (0.5,)
    assert road(0.4999) == 0.0 and road(0.5) == 0.1
    assert isinstance(road(1.0), float)
    np.testing.assert_array_equal(road(np.array([[0.0, 1.0]])), [[0.0, 0.1]])


def test_bump_shape():
    road = bump(0.08, length=2.0, speed=10.0, t0=1.0)
    assert road.breakpoints == (1.0, 1.2)
    assert road(1.1) == pytest.approx(0.08)
    assert road(1.05) == pytest.approx(0.04)
    assert road(0.99) == 0.0 and road(1.21) == 0.0
    t = np.linspace(0.0, 3.0, 3001)
    # Area under a haversine is h L / 2 in space, h (L/V) / 2 in time.
    assert np.trapezoid(road(t), t) == pytest.approx(0.08 * 0.2 / 2, rel=1e-6)


@pytest.mark.parametrize("kwargs,name", [
    ({"height": np.nan}, "height"), ({"length": 0.0}, "length"),
    ({"speed": -1.0}, "speed"), ({"t0": -0.1}, "t0"), ({"height": "1"}, "height"),
])
def test_bump_rejects_bad_arguments(kwargs, name):
    with pytest.raises((ValueError, TypeError), match=name):
        bump(**kwargs)


def test_step_rejects_bad_arguments():
    with pytest.raises(ValueError, match="height"):
        step(np.inf)
    with pytest.raises(ValueError, match="t0"):
        step(0.1, -1.0)


def test_bump_train_shape_and_breakpoints():
    road = bump_train(0.02, length=1.0, speed=10.0, spacing=2.5, count=3, t0=0.5)
    assert road.breakpoints == pytest.approx((0.5, 0.6, 0.75, 0.85, 1.0, 1.1))
    # Each bump a haversine, flat between and after the last.
    for start in (0.5, 0.75, 1.0):
        assert road(start + 0.05) == pytest.approx(0.02)
        assert road(start + 0.025) == pytest.approx(0.01)
    assert road(0.7) == 0.0 and road(1.25) == 0.0 and road(0.49) == 0.0
    # One bump is bump(); back-to-back bumps need spacing >= length.
    np.testing.assert_allclose(bump_train(0.02, 1.0, 10.0, 1.0, 1, 0.5)(np.linspace(0, 1, 101)),
                               bump(0.02, 1.0, 10.0, 0.5)(np.linspace(0, 1, 101)))
    with pytest.raises(ValueError, match="spacing must be >= 1"):
        bump_train(length=1.0, spacing=0.5)
    with pytest.raises(TypeError, match="count must be an integer"):
        bump_train(count=2.5)
    with pytest.raises(ValueError, match="count must be an integer >= 1"):
        bump_train(count=0)


def test_pothole_shape():
    road = pothole(0.04, length=0.5, speed=10.0, t0=1.0, edge=0.1)
    assert road.breakpoints == pytest.approx((1.0, 1.01, 1.04, 1.05))
    assert road(1.005) == pytest.approx(-0.02)          # half-way down the rim
    assert road(1.025) == pytest.approx(-0.04)          # flat bottom
    assert road(0.999) == 0.0 and road(1.051) == 0.0
    sharp = pothole(0.04, length=0.5, speed=10.0, t0=1.0, edge=0.0)
    assert sharp.breakpoints == pytest.approx((1.0, 1.05)) and sharp.max_step == np.inf
    assert sharp(1.0001) == pytest.approx(-0.04)
    with pytest.raises(ValueError, match=r"edge must be in \[0, 0.25\]"):
        pothole(length=0.5, edge=0.3)
    with pytest.raises(ValueError, match="depth must be > 0"):
        pothole(depth=-0.05)


def test_sine_and_chirp_roads():
    road = sine_road(0.01, frequency=2.0, t0=0.5, cycles=3)
    assert road.breakpoints == (0.5, 2.0)
    assert road(0.625) == pytest.approx(0.01) and road(0.4) == 0.0 and road(2.1) == 0.0
    assert road.max_step == pytest.approx(1 / 40)
    t = np.linspace(0.0, 10.0, 200001)
    for method in ("linear", "logarithmic"):
        chirp = chirp_road(0.02, f_start=1.0, f_end=8.0, duration=10.0, method=method)
        h = chirp(t)
        assert abs(h[0]) < 1e-15 and np.max(np.abs(h)) == pytest.approx(0.02, rel=1e-4)
        # Cycles in the sweep = integral of the instantaneous frequency: 45 linear,
        # (8 - 1) 10 / ln 8 = 33.7 logarithmic.
        cycles = np.count_nonzero(np.diff(np.sign(h[1:])) > 0)
        assert cycles == (45 if method == "linear" else 33)
    with pytest.raises(ValueError, match="method must be one of"):
        chirp_road(method="quadratic")
    with pytest.raises(ValueError, match="frequency must be > 0"):
        sine_road(frequency=0.0)


@pytest.mark.parametrize("road", [
    step(0.1, 0.5), bump(), bump_train(), pothole(), sine_road(), chirp_road(),
    iso8608_road("C", 20.0, 100.0, seed=1), measured_road([0.0, 1.0], [0.0, 0.01], 5.0),
], ids=repr)
def test_every_road_is_a_picklable_vectorised_road(road):
    t = np.linspace(0.0, 3.0, 301)
    copy = pickle.loads(pickle.dumps(road))
    np.testing.assert_array_equal(copy(t), road(t))
    assert road(t).shape == t.shape and isinstance(road(1.0), float)
    assert isinstance(road, Road) and road.max_step > 0


# -- extreme times and parameters: finite heights, or a clear refusal -----------------------
EXTREME_TIMES = np.array([-1e308, -1e300, -1.0, 0.0, 1e-300, 0.3, 1.0, 1e15, 1e300, 1e308])
EXTREME_ROADS = {
    "step": lambda: step(1e308, 1e308),
    "bump": lambda: bump(1e308, 1e308, 1e308, 1e300),
    "bump, slow": lambda: bump(0.1, 1.0, 1e-300, 0.0),
    "bump_train": lambda: bump_train(-1e308, 1e-300, 1e-10, 1e-300, 100_000, 0.0),
    "pothole": lambda: pothole(1e308, 1e308, 1e308, 1e300, 1e307),
    "pothole, sharp": lambda: pothole(0.05, 1e-300, 1e-10, 0.0, 0.0),
    "sine, endless": lambda: sine_road(1e308, 1e6, 0.0),
    "sine, slow": lambda: sine_road(0.01, 1e-300, 1e300, 1e-10),
    "chirp": lambda: chirp_road(1e308, 1e6, 1e-300, 1e300, 0.0),
    "chirp, linear": lambda: chirp_road(1e308, 1e-300, 1e6, 1e300, 1e300, "linear"),
}


@pytest.mark.parametrize("make", list(EXTREME_ROADS.values()), ids=list(EXTREME_ROADS))
def test_extreme_roads_give_finite_heights_at_any_finite_time(make):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")      # no overflow, not even a silenced one
        road = make()
        heights = road(EXTREME_TIMES)
        singles = [road(t) for t in EXTREME_TIMES]
    assert np.isfinite(heights).all()
    np.testing.assert_array_equal(heights, singles)
    assert all(np.isfinite(road.breakpoints)) and road.max_step > 0


@pytest.mark.parametrize("road", [step(), bump(), bump_train(), pothole(), sine_road(),
                                  chirp_road(), measured_road([0.0, 1.0], [0.0, 0.01], 5.0)],
                         ids=repr)
@pytest.mark.parametrize("t", [np.nan, np.inf, -np.inf, [0.0, np.nan]])
def test_non_finite_times_are_refused(road, t):
    with pytest.raises(ValueError, match="t must be finite times"):
        road(t)


@pytest.mark.parametrize("make, match", [
    (lambda: bump(0.1, 1e-308, 1e308), "length and speed give the road a feature of 0 s"),
    (lambda: bump_train(0.1, 1e-300, 1e300, 1.0), "length and speed"),
    (lambda: bump_train(0.1, 1.0, 1e-300, 1e300, 10), "beyond any finite time"),
    (lambda: pothole(0.05, 0.5, 1e10, 0.0, 1e-320), "edge and speed"),
    (lambda: pothole(0.05, 1e-300, 1e300, 0.0, 0.0), "length and speed"),
    (lambda: sine_road(0.01, 1e-300, 1.0, 1e10), "beyond any finite time"),
    (lambda: chirp_road(0.01, 1e6, 1.0, 1e303), "f_start, f_end and duration"),
    (lambda: bump(0.1, 1e308, 1e-300), "beyond any finite time"),
])
def test_degenerate_extreme_roads_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize("make", [step, bump, bump_train, pothole, sine_road, chirp_road])
@pytest.mark.parametrize("value", [np.nan, np.inf, "1", None, [1.0, 2.0], True])
def test_every_constructor_refuses_what_is_not_one_finite_number(make, value):
    with pytest.raises((TypeError, ValueError)):
        make(value)


@pytest.mark.parametrize("method", ["linear", "logarithmic"])
@pytest.mark.parametrize("f_start, f_end", [(0.5, 20.0), (20.0, 0.5), (3.0, 3.0)])
def test_the_chirp_is_scipys(method, f_start, f_end):
    import scipy.signal

    t = np.linspace(-1.0, 12.0, 5001)
    road = chirp_road(1.0, f_start, f_end, duration=10.0, t0=0.5, method=method)
    tau = np.clip(t - 0.5, 0.0, 10.0)
    expected = np.where((t >= 0.5) & (t <= 10.5), scipy.signal.chirp(
        tau, f_start, 10.0, f_end, method=method, phi=-90.0), 0.0)
    # Phases up to 2 pi 200 rad: a few ulps of them apart.
    np.testing.assert_allclose(road(t), expected, rtol=0, atol=1e-11)


def test_a_nearly_constant_logarithmic_chirp_is_a_sine():
    # scipy's formula loses the phase to cancellation here; expm1 keeps it.
    t = np.linspace(0.0, 20.0, 1001)
    road = chirp_road(1.0, 1.0, 1.0 + 1e-12, duration=20.0, method="logarithmic")
    np.testing.assert_allclose(road(t), np.sin(2 * np.pi * t), rtol=0, atol=1e-9)


MAGNITUDES = st.builds(lambda sign, e: sign * 10.0 ** e, st.sampled_from([1.0, -1.0]),
                       st.integers(-320, 308))
TIMES = st.one_of(MAGNITUDES, st.floats(-1e3, 1e3))


@given(kind=st.sampled_from(["bump", "bump_train", "pothole", "sine", "chirp"]),
       values=st.lists(MAGNITUDES, min_size=5, max_size=5),
       times=st.lists(TIMES, min_size=1, max_size=5))
@settings(max_examples=150, deadline=None)
def test_any_finite_road_is_refused_or_finite_everywhere(kind, values, times):
    import warnings

    a, b, c, d, e = values
    make = {"bump": lambda: bump(a, abs(b), abs(c), abs(d)),
            "bump_train": lambda: bump_train(a, abs(b), abs(c), abs(b) + abs(d), 3, abs(e)),
            "pothole": lambda: pothole(abs(a), abs(b), abs(c), abs(d), abs(b) * 0.25),
            "sine": lambda: sine_road(a, min(abs(b), 1e6), abs(c), abs(d)),
            "chirp": lambda: chirp_road(a, min(abs(b), 1e6), min(abs(c), 1e6), abs(d),
                                        abs(e))}[kind]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            road = make()
        except ValueError as error:
            assert "road" in str(error) or "must be" in str(error)
            return
        heights = road(np.array(times))
    assert np.isfinite(heights).all()
    assert (np.abs(heights) <= abs(a) * (1 + 1e-12)).all()

import pickle

import numpy as np
import pytest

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

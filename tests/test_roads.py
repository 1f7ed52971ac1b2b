import numpy as np
import pytest

from mrcontrol import bump, step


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

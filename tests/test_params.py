import math

import numpy as np
import pytest

from mrcontrol import QuarterCarParams
from mrcontrol.model import GRAVITY


def test_defaults_are_the_papers_values():
    p = QuarterCarParams()
    assert p.as_dict() == {
        "m_p": 50.0, "c_p": 1000.0, "k_p": 40e3, "m_s": 350.0,
        "c_s": 1000.0, "k_s": 60e3, "m_us": 40.0, "k_t": 180e3,
    }
    assert p.static_load == pytest.approx(440.0 * GRAVITY)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
@pytest.mark.parametrize("field", ["m_p", "c_s", "k_t"])
def test_invalid_values_name_the_field(field, value):
    if field == "c_s" and value == 0.0:
        pytest.skip("c_s = 0 is valid: see test_a_car_without_basal_damping")
    with pytest.raises(ValueError, match=rf"QuarterCarParams\.{field} .*{value}"):
        QuarterCarParams(**{field: value})


def test_a_car_without_basal_damping():
    # The MR damper as the only suspension damper: c_s = 0 is a valid car.
    import control

    import mrcontrol

    car = QuarterCarParams(c_s=0.0)
    assert car.c_s == 0.0
    poles = control.poles(mrcontrol.passive_statespace(car))
    assert np.all(poles.real < 0)


def test_non_numbers_are_type_errors():
    with pytest.raises(TypeError, match="m_s"):
        QuarterCarParams(m_s="heavy")
    with pytest.raises(TypeError, match="m_s"):
        QuarterCarParams(m_s=True)


def test_frozen_and_replace():
    p = QuarterCarParams()
    with pytest.raises(AttributeError):
        p.m_s = 400.0
    q = p.replace(c_s=1500)
    assert q.c_s == 1500.0 and p.c_s == 1000.0
    with pytest.raises(ValueError, match="unknown QuarterCarParams field"):
        p.replace(mass=1.0)
    with pytest.raises(ValueError, match="c_s"):
        p.replace(c_s=-3.0)

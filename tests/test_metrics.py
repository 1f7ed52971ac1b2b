import json

import control
import numpy as np
import pytest

from mrcontrol import peak, quarter_car, rms, simulate, step
from mrcontrol.metrics import PerformanceTable, improvement_percent


def test_rms_and_peak_of_samples():
    assert rms([3.0, -4.0]) == pytest.approx(np.sqrt(12.5))
    assert peak([1.0, -7.0, 2.0]) == 7.0
    t = np.linspace(0, 1, 100001)
    # Non-uniform sampling: trapezoidal time average of sin^2 is 1/2.
    t = np.sort(np.concatenate([t, np.random.default_rng(0).uniform(0, 1, 1000)]))
    resp = control.TimeResponseData(t, np.sin(2 * np.pi * t), output_labels=["y"], issiso=True)
    assert rms(resp, "y") == pytest.approx(np.sqrt(0.5), rel=1e-6)


def test_rms_of_a_response_and_window():
    resp = simulate(quarter_car(), step(0.1, 0.5), 1.0)
    assert rms(resp, "x_p", t_range=(0.0, 0.49)) == 0.0
    assert rms(resp, "x_r", t_range=(0.5, 1.0)) == pytest.approx(0.1)
    assert rms(resp, "v_s") > 0    # a state name works too
    with pytest.raises(ValueError, match="unknown signal 'y2'.*a_p"):
        rms(resp, "y2")
    with pytest.raises(ValueError, match="name is required"):
        rms(resp)
    with pytest.raises(ValueError, match="t_range"):
        rms(resp, "x_p", t_range=(2.0, 1.0))


def test_non_finite_samples_raise():
    with pytest.raises(ValueError, match="non-finite"):
        rms([1.0, np.nan])
    with pytest.raises(ValueError, match="no samples"):
        peak([])


def test_improvement_formula_matches_the_papers_table():
    # The paper's Table 3 improvements follow from its printed RMS values.
    assert improvement_percent(2.8609, 4.0205) == pytest.approx(-28.84, abs=0.005)
    assert improvement_percent(2.6248, 3.6375) == pytest.approx(-27.84, abs=0.005)
    assert improvement_percent(0.0949, 0.0998) == pytest.approx(-4.91, abs=0.005)
    # 0.0031 vs 0.0047 gives -34.04 only to the printed digits (-34.04 %).
    assert improvement_percent(0.0031, 0.0047) == pytest.approx(-34.04, abs=0.01)
    assert improvement_percent(5.0, 4.0) == 25.0
    with pytest.raises(ValueError, match="non-zero"):
        improvement_percent(1.0, 0.0)


def test_table_prints_and_serialises():
    table = PerformanceTable(
        {"passive": {"a": 2.0, "b": 1.0}, "fuzzy": {"a": 1.5, "b": 1.2}},
        baseline="passive", labels={"a": "accel"}, title="T")
    text = str(table)
    assert text.splitlines()[0] == "T"
    assert "accel" in text and "-25.00" in text and "+20.00" in text
    data = json.loads(table.to_json())
    assert data["improvement_percent"] == {"fuzzy": {"a": -25.0, "b": pytest.approx(20.0)}}
    with pytest.raises(ValueError, match="baseline"):
        PerformanceTable({"a": {"x": 1.0}}, baseline="b")
    with pytest.raises(ValueError, match="metrics"):
        PerformanceTable({"a": {"x": 1.0}, "b": {"y": 1.0}})


def test_rms_neither_overflows_nor_underflows():
    # Squares of 1e200 overflow and of 1e-200 underflow; the RMS is taken scaled by the peak.
    for scale in (1e200, 1e-200, 5e-324):
        assert rms([scale, -scale]) == pytest.approx(scale, rel=1e-12)
    assert rms([0.0, 0.0]) == 0.0

"""Frequency response of the (nonlinear) loop: stepped sine and random-road H1."""

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import (
    closed_loop,
    random_road_transmissibility,
    stepped_sine_transmissibility,
    transmissibility,
)
from mrcontrol.analysis import plot_loop_transmissibility

FREQUENCIES = np.geomspace(0.5, 20.0, 10)
OUTPUTS = ["x_p", "a_p", "x_us"]


@pytest.fixture(scope="module")
def passive():
    return closed_loop(None)


@pytest.fixture(scope="module")
def passive_frd(passive):
    return stepped_sine_transmissibility(passive, FREQUENCIES, 0.01, OUTPUTS)


def test_stepped_sine_of_the_passive_car_is_its_linear_transmissibility(passive_frd):
    # RK4 at 1 ms leaves ~5e-6 at 20 Hz (measured 4.7e-6 in magnitude) and the 10 s
    # settling ~1e-6 of the slowest mode (0.69 1/s); 1 % is the requirement,
    # met with a wide margin.
    assert isinstance(passive_frd, control.FrequencyResponseData)
    assert passive_frd.output_labels == OUTPUTS and passive_frd.input_labels == ["x_r"]
    assert np.allclose(passive_frd.omega, 2 * np.pi * FREQUENCIES)
    linear = transmissibility(outputs=OUTPUTS, omega=passive_frd.omega).complex
    ratio = passive_frd.complex / linear
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.01
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 1.0
    assert np.max(np.abs(np.abs(ratio) - 1)) < 1e-4        # what it actually achieves
    assert passive_frd.distortion.max() < 1e-3               # a linear car: no harmonics
    assert passive_frd.amplitude == 0.01 and passive_frd.duration == pytest.approx(30.0)


def test_semi_active_gain_depends_on_the_amplitude():
    loop = closed_loop(mrcontrol.skyhook(), damper=mrcontrol.paper.paper_damper())
    body = mrcontrol.passive_modes()[0].natural_frequency          # 1.67 Hz, sprung mass
    f = [body, 3.0]
    small = stepped_sine_transmissibility(loop, f, 0.002, settle_time=6.0)
    large = stepped_sine_transmissibility(loop, f, 0.02, settle_time=6.0)
    gain_small, gain_large = np.abs(small.complex).ravel(), np.abs(large.complex).ravel()
    # Measured: 2.22 against 2.09 at the body mode, 1.02 against 0.75 at 3 Hz.
    assert abs(gain_small[0] / gain_large[0] - 1) > 0.03
    assert abs(gain_small[1] / gain_large[1] - 1) > 0.2
    # Harmonics: measured 1.2 % and 2.0 % of the fundamental at the body mode, against
    # 1e-5 for the passive car.
    assert min(small.distortion[0, 0], large.distortion[0, 0]) > 5e-3


def test_random_road_h1_of_the_passive_car(passive):
    roads = [mrcontrol.iso8608_road("C", 20.0, 400.0, seed=s) for s in range(4)]
    frd = random_road_transmissibility(passive, roads, 20.0)
    f = frd.omega / (2 * np.pi)
    band = (f >= 2.5) & (f <= 20.0)
    linear = transmissibility(outputs=["x_p"], omega=frd.omega[band]).complex.ravel()
    error = np.abs(frd.complex.ravel()[band] / linear - 1)
    # Away from the lightly damped body mode (half-power width 0.22 Hz against the 0.12 Hz
    # resolution of 8192-sample Hann segments) the H1 bias is small: measured 2.0 % at 2.8 Hz,
    # the edge nearest the body mode, 1.2 % from 10 to 20 Hz.
    assert error.max() < 0.03
    assert frd.coherence[0, band].min() > 0.95
    assert f[0] == pytest.approx(1.0 / 8.192)


def test_plot_over_the_linear_transmissibility(passive_frd):
    cplt = plot_loop_transmissibility({"simulated passive": passive_frd})
    assert isinstance(cplt, control.ControlPlot) and cplt.axes.shape == (1, 2)
    lines = cplt.lines[0, 0]                  # x_p / x_r: the linear curve, the measured one
    assert len(lines) == 2 and lines[1].get_marker() == "o"
    assert np.allclose(lines[1].get_xdata(), FREQUENCIES)
    assert "(-)" in cplt.axes[0, 0].get_ylabel()
    assert "(1/s^2)" in cplt.axes[0, 1].get_ylabel()          # a_p / x_r apart
    assert lines[1].get_color() == mrcontrol.analysis.controller_color("simulated passive")
    phased = plot_loop_transmissibility({"passive": passive_frd}, output="x_p", phase=True)
    assert phased.axes.shape == (2, 1) and phased.axes[1, 0].get_ylabel() == "phase (deg)"


def test_bad_input(passive):
    with pytest.raises(ValueError, match="frequencies must be > 0"):
        stepped_sine_transmissibility(passive, [1.0, 0.0], 0.01)
    with pytest.raises(ValueError, match="frequencies must be > 0"):
        stepped_sine_transmissibility(passive, [-2.0], 0.01)
    with pytest.raises(ValueError, match="distinct"):
        stepped_sine_transmissibility(passive, [1.0, 1.0], 0.01)
    with pytest.raises(ValueError, match="amplitude must be > 0"):
        stepped_sine_transmissibility(passive, [1.0], 0.0)
    with pytest.raises(ValueError, match="outputs.*'x_q'"):
        stepped_sine_transmissibility(passive, [1.0], 0.01, outputs=["x_q"])
    with pytest.raises(ValueError, match="cycles"):
        stepped_sine_transmissibility(passive, [1.0], 0.01, cycles=0)
    with pytest.raises(TypeError, match="python-control system"):
        stepped_sine_transmissibility(mrcontrol.skyhook, [1.0], 0.01)
    with pytest.raises(ValueError, match="outputs.*'x_q'"):
        random_road_transmissibility(passive, mrcontrol.sine_road(), 2.0, outputs="x_q")
    with pytest.raises(ValueError, match="discard"):
        random_road_transmissibility(passive, mrcontrol.sine_road(), 2.0, discard=3.0)
    with pytest.raises(ValueError, match="unknown controller"):
        plot_loop_transmissibility(["skyhok"])


def test_a_loop_that_has_not_settled_is_reported(passive):
    with pytest.warns(UserWarning, match="had not settled at 1.6"):
        stepped_sine_transmissibility(passive, [1.6716], 0.01, cycles=2, settle_cycles=2,
                                      settle_time=0.0)

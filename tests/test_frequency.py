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


def test_array_params_would_change_the_car_per_frequency_and_are_refused(passive):
    # params apply to every frequency: one car. An array of values is not broadcast silently.
    with pytest.raises(ValueError, match=r"params\['plant_m_s'\] holds 2 values.*every "
                                         "frequency.*simulate_batch"):
        stepped_sine_transmissibility(passive, [4, 8], 0.01, params={"plant_m_s": [300, 400]})
    roads = [mrcontrol.iso8608_road("C", 20.0, 400.0, seed=s) for s in range(2)]
    with pytest.raises(ValueError, match=r"params\['plant_m_s'\] holds 2 values.*every road"):
        random_road_transmissibility(passive, roads, 2.0,
                                     params={"plant_m_s": np.array([300.0, 400.0])})


def test_one_value_in_an_array_counts_as_that_value(passive):
    # As in mrcontrol.simulate: [400.0] is 400.0, for every frequency.
    heavy = stepped_sine_transmissibility(passive, [4.0], 0.01, params={"plant_m_s": [400.0]},
                                          settle_time=5.0)
    car = mrcontrol.QuarterCarParams().replace(m_s=400.0)
    linear = transmissibility(car, outputs=["x_p"], omega=heavy.omega).complex
    # 5 s of settling leaves 0.1 % (measured 0.12 %); the paper's car (350 kg) is 14 % off.
    assert np.allclose(heavy.complex, linear, rtol=5e-3)


@pytest.mark.parametrize("frequencies,kwargs,match", [
    ([1e-12], {}, "15,000,000,000,000,000 integration step"),
    ([1e-12, 4.0], {}, "x 2 scenario"),
    ([1e-310], {}, "beyond the float range"),
    ([4.0], {"step": 1e-12}, "state updates, more than the limit"),
    ([1e308], {}, "frequencies: the highest frequency .* below the float range"),
    ([4.0], {"cycles": 10**400}, r"cycles must be an integer in \[1, 1e\+06\]"),
    ([4.0], {"step": 1e300}, "dt = 1e.300 s .*longer than the test"),
])
def test_a_sweep_that_would_cost_too_much_is_refused_at_once(passive, frequencies, kwargs,
                                                             match):
    # 1e-12 Hz settles for 10 periods, 1e13 s: 1.5e16 steps of 1 ms, refused before any
    # array is allocated, with the cost and the limit's key in the message.
    with pytest.raises(ValueError, match=match):
        stepped_sine_transmissibility(passive, frequencies, 0.01, **kwargs)


def test_a_random_road_sweep_that_would_cost_too_much_is_refused(passive):
    road = mrcontrol.iso8608_road("C", 20.0, 400.0, seed=0)
    with pytest.raises(ValueError, match="random_road_transmissibility would take .* state "
                                         "updates"):
        random_road_transmissibility(passive, road, 5.0, dt=1e-12)
    with pytest.raises(ValueError, match="holds 2 samples .* at least 16"):
        random_road_transmissibility(passive, road, 1.0, discard=0.999)


@pytest.mark.parametrize("road", [lambda t: 0.0 * t, lambda t: 0.1 + 0.0 * t,
                                  mrcontrol.step(0.05, 0.5)])
def test_a_road_without_excitation_is_refused(passive, road):
    # Zero, constant, or constant once the start-up (1 s) is discarded: a zero spectrum,
    # whose H1 would be 0/0 at every frequency.
    with pytest.raises(ValueError, match="the road has no excitation"):
        random_road_transmissibility(passive, road, 4.0)


def test_random_road_h1_does_not_depend_on_the_roads_scale(passive):
    # H1 and the coherence are scale-free: 1e160 m and 1e-160 m roads (whose spectra
    # would overflow or underflow) give the gains of the road itself. The car is linear
    # and both runs take the same steps (the road's max_step is kept), so they agree to
    # rounding.
    road = mrcontrol.iso8608_road("C", 20.0, 400.0, seed=0)
    reference = random_road_transmissibility(passive, road, 2.0, discard=0.5)
    for scale in (1e160, 1e-160):
        frd = random_road_transmissibility(passive, _Scaled(road, scale), 2.0, discard=0.5)
        assert np.all(np.isfinite(frd.complex)) and np.all(np.isfinite(frd.coherence))
        # Measured: gains within 1e-9, coherence within 1.3e-6 (bins of low coherence,
        # where it is a small difference of sums).
        assert np.allclose(frd.complex, reference.complex, rtol=1e-7)
        assert np.allclose(frd.coherence, reference.coherence, rtol=1e-5, atol=1e-9)


class _Scaled(mrcontrol.roads.profiles.Road):
    """A road times a number, with the road's step limit and breakpoints."""

    def __init__(self, road, scale):
        self.road, self.scale = road, scale
        self.max_step, self.breakpoints = road.max_step, tuple(road.breakpoints)

    def height(self, t):
        return self.scale * self.road(t)


def _zero_output_system():
    # No states, one output that ignores the road: gain 0 at every frequency.
    return control.nlsys(None, lambda t, x, u, params: np.zeros(1), inputs=["x_r"],
                         outputs=["y"], name="deaf")


def test_an_output_that_stays_zero_has_no_distortion_and_zero_coherence():
    # The fit leaves nothing: distortion 0, not 0/0; no output power: coherence 0.
    deaf = _zero_output_system()
    frd = stepped_sine_transmissibility(deaf, [10.0], 0.01, outputs=["y"], cycles=2,
                                        settle_cycles=2, settle_time=0.5, engine="numpy")
    assert frd.complex.ravel()[0] == 0 and frd.distortion.ravel()[0] == 0.0
    road = mrcontrol.iso8608_road("C", 20.0, 400.0, seed=0)
    h1 = random_road_transmissibility(deaf, road, 1.5, outputs=["y"], discard=0.5,
                                      engine="numpy")
    assert np.all(h1.complex == 0) and np.all(h1.coherence == 0)


def test_conflicting_arguments_of_the_loop_plot_are_refused(passive_frd):
    road = mrcontrol.iso8608_road("C", 20.0, 400.0, seed=0)
    with pytest.raises(ValueError, match="frequencies and amplitude are those of stepped"):
        plot_loop_transmissibility(["passive"], amplitude=0.02, roads=[road])
    with pytest.raises(ValueError, match="frequencies and amplitude are those of stepped"):
        plot_loop_transmissibility(["passive"], frequencies=[1.0, 2.0], roads=[road])
    with pytest.raises(ValueError, match="duration is the simulated time of the random"):
        plot_loop_transmissibility(["passive"], duration=5.0)
    with pytest.raises(ValueError, match="amplitude, params describe.* measured already"):
        plot_loop_transmissibility({"p": passive_frd}, amplitude=0.02,
                                   params={"plant_m_s": 300.0})

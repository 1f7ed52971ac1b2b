import control
import numpy as np
import pytest

from mrcontrol import QuarterCarParams, passive_modes, plot_transmissibility, transmissibility
from mrcontrol.analysis import undamped_natural_frequencies


def test_modes_of_the_paper_car():
    modes = passive_modes()
    np.testing.assert_allclose([m.natural_frequency for m in modes],
                               [1.672, 4.861, 12.325], atol=1e-3)
    np.testing.assert_allclose([m.damping_ratio for m in modes],
                               [0.066, 0.377, 0.170], atol=1e-3)
    assert [m.dominant_mass for m in modes] == ["sprung", "seat", "unsprung"]
    for m in modes:
        assert m.energy_fractions.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(undamped_natural_frequencies(), [1.666, 4.857, 12.374],
                               atol=1e-3)


def test_single_mass_limit():
    # Heavy stiff wheel and seat: the body bounces at sqrt(k_s/m_s)/(2 pi).
    p = QuarterCarParams(m_p=1e-3, k_p=1e3, k_t=1e12, m_us=1e-3, c_p=1e-3)
    f = undamped_natural_frequencies(p)
    assert np.isclose(f, np.sqrt(p.k_s / p.m_s) / (2 * np.pi), rtol=1e-3).any()


def test_transmissibility_of_the_seat():
    frd = transmissibility(outputs=["x_p", "x_s", "x_us", "a_p"])
    assert isinstance(frd, control.FrequencyResponseData)
    assert frd.input_labels == ["x_r"]
    assert frd.output_labels == ["x_p", "x_s", "x_us", "a_p"]
    mag = np.abs(frd.complex[0, 0])
    f = frd.omega / (2 * np.pi)
    assert mag[0] == pytest.approx(1.0, abs=0.01)          # DC gain 1 (at 0.1 Hz)
    k = mag.argmax()
    assert mag[k] == pytest.approx(8.8, abs=0.05)
    assert f[k] == pytest.approx(1.667, abs=0.01)
    # Exactly one peak: the magnitude rises to it and falls after it.
    slopes = np.sign(np.diff(mag))
    assert np.count_nonzero(np.diff(slopes) < 0) == 1
    # Seat acceleration is omega^2 times seat displacement.
    np.testing.assert_allclose(np.abs(frd.complex[3, 0]), frd.omega**2 * mag, rtol=1e-9)


def test_transmissibility_bad_input():
    with pytest.raises(ValueError, match="unknown signal 'y2'"):
        transmissibility(outputs=["y2"])
    with pytest.raises(ValueError, match="omega"):
        transmissibility(omega=[-1.0, 2.0])


def test_plot_transmissibility_uses_hz_and_db():
    cplt = plot_transmissibility(transmissibility(outputs=["x_p"]))
    ax = cplt.axes[0, 0]
    assert "Hz" in ax.get_xlabel()
    assert ax.get_yscale() == "log" and "(-)" in ax.get_ylabel()
    ax = plot_transmissibility(transmissibility(outputs=["x_p"]), dB=True).axes[0, 0]
    assert ax.get_yscale() == "linear" and "dB" in ax.get_ylabel()
    with pytest.raises(TypeError, match="FrequencyResponseData"):
        plot_transmissibility([1, 2])

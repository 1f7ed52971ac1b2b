"""Spencer modified Bouc-Wen damper: published set, SI conversion, loops."""

import numpy as np
import pytest

from mrcontrol.damper import (
    SPENCER_1997,
    SpencerBoucWen,
    SpencerParameters,
    dissipated_energy,
    hysteresis_loop,
)


def test_published_set_in_si():
    # Spencer et al. (1997) in N, cm, V -> SI: x100 per cm, x1e4 per cm^-2.
    p = SPENCER_1997
    assert (p.c0a, p.c0b, p.k0) == (2100.0, 350.0, 4690.0)
    assert (p.c1a, p.c1b, p.k1, p.x0) == (28300.0, 295.0, 500.0, 0.143)
    assert (p.alpha_a, p.alpha_b) == (14000.0, 69500.0)
    assert (p.gamma, p.beta, p.A, p.n, p.eta, p.u_max) == (3.63e6, 3.63e6, 301.0, 2.0,
                                                           190.0, 2.25)


def test_current_maps_to_voltage_and_rest_force_is_preload():
    m = SpencerBoucWen()
    assert np.allclose(m.command_voltage([0.0, 1.0, 2.0, 3.0]), [0.0, 1.125, 2.25, 2.25])
    assert float(m.force(np.zeros(4), 0.0)) == pytest.approx(-500.0 * 0.143)


def test_bad_parameters():
    with pytest.raises(TypeError, match="SpencerParameters"):
        SpencerBoucWen({"c0a": 1.0})
    bad = SpencerParameters(**{**SPENCER_1997.__dict__, "eta": -1.0})
    with pytest.raises(ValueError, match="eta"):
        SpencerBoucWen(bad)


@pytest.mark.slow
def test_loop_grows_with_current_and_is_dissipative():
    # 5 Hz, +/-5 mm (the paper's Fig. 1 test). Measured energies per cycle:
    # 6.5, 11.6, 16.5, 26.2 J at 0, 0.5, 1, 2 A; force range 0.78 to 2.8 kN.
    model = SpencerBoucWen()
    currents = (0.0, 0.5, 1.0, 2.0)
    loops = [hysteresis_loop(model, 0.005, 5.0, i) for i in currents]
    # The dissipated energy is the area of the loop, int F v dt over the cycle.
    energies = [np.trapezoid(loop.force * loop.velocity, loop.time) for loop in loops]
    assert dissipated_energy(model, 0.005, 5.0, 1.0) == pytest.approx(energies[2],
                                                                      rel=1e-12)
    assert energies[0] > 5.0
    assert np.all(np.diff(energies) > 3.0)
    spans = [np.ptp(loop.force) for loop in loops]
    assert np.all(np.diff(spans) > 200.0)
    # Three cycles reach the steady loop: start and end force within 1 N.
    assert abs(loops[2].force[0] - loops[2].force[-1]) < 1.0


def test_coil_filter_is_first_order():
    # u' = -eta (u - v): from rest towards 2 A -> 2.25 V at rate eta.
    m = SpencerBoucWen()
    state = np.zeros(4)
    assert m.derivatives(state, 0.0, 2.0)[3] == pytest.approx(190.0 * 2.25)

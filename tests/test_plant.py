import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import QuarterCarParams, passive_statespace, quarter_car
from mrcontrol.model import OUTPUT_NAMES, STATE_NAMES, plant_dynamics, plant_outputs


def test_block_signals_and_prefixed_params():
    car = quarter_car()
    assert car.name == "plant"
    assert car.input_labels == ["x_r", "F_MR"]
    assert car.state_labels == list(STATE_NAMES)
    assert car.output_labels == list(OUTPUT_NAMES)
    assert set(car.params) == {f"plant_{k}" for k in QuarterCarParams().as_dict()}
    other = quarter_car(name="car2")
    assert set(other.params).isdisjoint(car.params)


def test_linearize_equals_analytic_model_and_keeps_names():
    car = QuarterCarParams(c_s=1800.0, m_s=300.0)
    lin = control.linearize(quarter_car(car), np.zeros(6), np.zeros(2), copy_names=True)
    ref = passive_statespace(car)
    # linearize uses central differences with eps = 1e-6 on a linear model:
    # the only error is rounding, ~1e-16 * |entry| / eps ~ 1e-10 relative.
    for name in "ABCD":
        a, b = getattr(lin, name), getattr(ref, name)
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-8 * np.abs(b).max())
    assert lin.input_labels == ref.input_labels
    assert lin.output_labels == ref.output_labels
    assert lin.state_labels == ref.state_labels


def test_analytic_model_against_eqs_5_to_7_by_hand():
    p = QuarterCarParams()
    x = np.array([0.01, 0.02, -0.005, 0.3, -0.2, 0.1])
    u = np.array([0.03, 250.0])
    x_p, x_s, x_us, v_p, v_s, v_us = x
    x_r, f = u
    a_p = -(p.k_p * (x_p - x_s) + p.c_p * (v_p - v_s)) / p.m_p
    a_s = (p.k_p * (x_p - x_s) + p.c_p * (v_p - v_s)
           - p.k_s * (x_s - x_us) - p.c_s * (v_s - v_us) - f) / p.m_s
    a_us = (p.k_s * (x_s - x_us) + p.c_s * (v_s - v_us) + f - p.k_t * (x_us - x_r)) / p.m_us
    sys = passive_statespace(p)
    np.testing.assert_allclose(sys.A @ x + sys.B @ u, [v_p, v_s, v_us, a_p, a_s, a_us],
                               rtol=1e-12)
    y = sys.C @ x + sys.D @ u
    named = dict(zip(OUTPUT_NAMES, y))
    assert named["a_rel"] == pytest.approx(a_s - a_us, rel=1e-12)
    assert named["tyre_force"] == pytest.approx(p.k_t * (x_r - x_us), rel=1e-12)
    assert named["seat_travel"] == pytest.approx(x_p - x_s)
    np.testing.assert_allclose(plant_outputs(x, u, p), y, rtol=1e-12, atol=1e-12)


def test_batch_broadcasting_matches_column_by_column():
    rng = np.random.default_rng(1)
    p = QuarterCarParams()
    x = rng.normal(size=(6, 7))
    u = rng.normal(size=(2, 7))
    fx = plant_dynamics(x, u, p)
    y = plant_outputs(x, u, p)
    assert fx.shape == (6, 7) and y.shape == (14, 7)
    for k in range(7):
        np.testing.assert_array_equal(fx[:, k], plant_dynamics(x[:, k], u[:, k], p))
        np.testing.assert_array_equal(y[:, k], plant_outputs(x[:, k], u[:, k], p))
    # One input shared by a batch of states.
    np.testing.assert_array_equal(
        plant_dynamics(x, u[:, 0], p)[:, 3], plant_dynamics(x[:, 3], u[:, 0], p))


def test_static_equilibrium_under_constant_road():
    p = QuarterCarParams()
    for height in (-0.04, 0.0, 0.07):
        x = np.array([height] * 3 + [0.0] * 3)
        np.testing.assert_array_equal(plant_dynamics(x, [height, 0.0], p), np.zeros(6))
    # From rest at zero, a road held at 0.05 m settles with every mass at 0.05 m.
    resp = mrcontrol.simulate(quarter_car(), lambda t: 0.05, 20.0, dt=0.01)
    final = resp.states[:3, -1]
    # Slowest mode decays as exp(-0.066 * 2 pi 1.67 t): ~1e-6 of 0.05 m at 20 s.
    np.testing.assert_allclose(final, 0.05, atol=5e-7)


def _energy(resp, p):
    x_p, x_s, x_us, v_p, v_s, v_us = resp.states
    kinetic = 0.5 * (p.m_p * v_p**2 + p.m_s * v_s**2 + p.m_us * v_us**2)
    potential = 0.5 * (p.k_p * (x_p - x_s)**2 + p.k_s * (x_s - x_us)**2 + p.k_t * x_us**2)
    return kinetic + potential


def test_energy_of_free_passive_response_never_increases():
    p = QuarterCarParams()
    x0 = [0.05, -0.02, 0.03, 0.0, 0.4, -1.0]
    resp = mrcontrol.simulate(quarter_car(p), lambda t: 0.0, 3.0, dt=1e-3, x0=x0)
    energy = _energy(resp, p)
    # Fixed-step RK4 at 1 ms: at h w <= 0.08 (the wheel hop, the fastest mode)
    # its amplification differs from the exact one by ~(h w)^6 / 144 < 2e-9
    # per step, far below the 1e-6 allowed here, while a real gain of energy
    # (a sign error in a damping term) would be O(1).
    assert np.all(np.diff(energy) <= 1e-6 * energy[0])
    assert energy[-1] < 1e-3 * energy[0]


def test_invalid_plant_arguments():
    with pytest.raises(TypeError, match="car must be a QuarterCarParams"):
        quarter_car(car=[1, 2])
    with pytest.raises(ValueError, match="car: unknown QuarterCarParams field"):
        quarter_car(car={"m_x": 1.0})
    with pytest.raises(ValueError, match="k_p"):
        quarter_car(car={"k_p": -1.0})
    with pytest.raises(TypeError, match="name"):
        quarter_car(name="")


def test_params_can_be_overridden_per_simulation():
    car = quarter_car()
    soft = mrcontrol.simulate(car, mrcontrol.step(0.1, 0.1), 1.0, params={"plant_c_s": 500.0})
    ref = mrcontrol.simulate(quarter_car(QuarterCarParams(c_s=500.0)),
                             mrcontrol.step(0.1, 0.1), 1.0)
    np.testing.assert_allclose(soft.outputs, ref.outputs, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="c_s"):
        mrcontrol.simulate(car, mrcontrol.step(0.1, 0.1), 1.0, params={"plant_c_s": -5.0})


def _tyre_response():
    t = np.linspace(0.0, 1.0, 11)
    return control.TimeResponseData(t, np.sin(t)[None], output_labels=["tyre_force"],
                                    issiso=False)


#: Every public function taking plant parameters, called with the car as ``car``.
CAR_FUNCTIONS = {
    "passive_statespace": lambda car: passive_statespace(car=car),
    "plant_dynamics": lambda car: plant_dynamics(np.zeros(6), np.zeros(2), car=car),
    "plant_outputs": lambda car: plant_outputs(np.zeros(6), np.zeros(2), car=car),
    "lqr_gains": lambda car: mrcontrol.controllers.lqr_gains(car=car),
    "lqr_controller": lambda car: mrcontrol.controllers.lqr_controller(car=car),
    "loop_branch": lambda car: mrcontrol.damper.loop_branch(car=car),
    "passive_modes": lambda car: mrcontrol.analysis.passive_modes(car=car),
    "undamped_natural_frequencies":
        lambda car: mrcontrol.analysis.undamped_natural_frequencies(car=car),
    "transmissibility": lambda car: mrcontrol.analysis.transmissibility(car=car, omega=[1.0]),
    "static_tyre_load": lambda car: mrcontrol.metrics.static_tyre_load(car=car),
    "tyre_load_ratio": lambda car: mrcontrol.metrics.tyre_load_ratio(_tyre_response(), car=car),
    "tyre_off_ground_time":
        lambda car: mrcontrol.metrics.tyre_off_ground_time(_tyre_response(), car=car),
    "paper_table": lambda car: mrcontrol.paper.paper_table(
        semi_active=None, car=car, responses={"passive": None}),
}


@pytest.mark.parametrize("name", sorted(CAR_FUNCTIONS))
def test_plant_parameters_go_by_car(name):
    call = CAR_FUNCTIONS[name]
    if name != "paper_table":              # its given response is a placeholder
        call(QuarterCarParams(m_s=300.0))
    with pytest.raises(TypeError, match=r"^car\b"):
        call("not a car")

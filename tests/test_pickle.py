"""Every block and loop the toolbox builds pickles, and simulates the same after loading.

A configured loop is saved (``pickle``), shipped to another process (dask
sends it with ``pickle``) or cached; each case below builds a loop, loads it
back from ``pickle.dumps`` and compares the two responses on the numpy engine.
The copy runs the same functions on the same numbers, so the responses are
equal to the last bit (``assert_array_equal``). The simulations are short
(50 ms over a 2 cm bump, at a 1 ms step whatever the blocks declare: equality,
not accuracy, is under test), about 0.2 s for a loop and its copy.
"""

import pickle

import numpy as np
import pytest

import mrcontrol
from mrcontrol.blocks import make_block, namespace
from mrcontrol.damper import (
    AccelerationBranch,
    BranchedDamper,
    ChoiPolynomialDamper,
    DamperModel,
    SpencerBoucWen,
    bouc_wen_damper,
    mr_damper,
)
from mrcontrol.loop import faults

DURATION = 0.05
ROAD = mrcontrol.bump(0.02, length=0.5, speed=10.0, t0=0.01)


class Viscous(DamperModel):
    """A user's damper model (module level, so that it pickles by reference)."""

    i_max = 2.0

    def force_xp(self, state, velocity, current):
        return (500.0 + 1000.0 * current) * velocity

    def current_xp(self, force, velocity, state):
        xp = namespace(force, velocity)
        return (force / xp.where(velocity == 0.0, 1.0, velocity) - 500.0) / 1000.0


def _user_law(t, x, u, params):
    return namespace(x, u).stack([params["c"] * u[0]])


def _user_block():
    return make_block(None, _user_law, inputs=["v_s"], outputs=["F_desired"], name="mine",
                      params={"c": 2000.0}, feedthrough={"F_desired": ["v_s"]})


def _every_fault():
    return [faults.sensor_noise("v_s", 0.01, bandwidth=50.0, seed=1),
            faults.sensor_bias("v_rel", 0.01),
            faults.sensor_drift("v_s", 0.01, t_start=0.02),
            faults.sensor_delay("v_rel", 0.002, order=2, method="pade"),
            faults.sensor_dropout("v_s", 0.025, 0.01, mode="hold"),
            faults.slow_coil(0.01), faults.driver_stuck(1.0, t_start=0.035)]


# Every damper model mrcontrol.damper exports (BranchedDamper wraps one: below).
MODELS = {name: model for name in mrcontrol.damper.__all__
          if isinstance(model := getattr(mrcontrol.damper, name), type)
          and issubclass(model, DamperModel) and model not in (DamperModel, BranchedDamper)}

LOOPS = {
    **{f"controller:{name}": (lambda name=name: mrcontrol.closed_loop(name))
       for name in mrcontrol.CONTROLLERS},
    **{f"model:{name}": (lambda model=model: mrcontrol.closed_loop("constant_max",
                                                                    damper=model()))
       for name, model in MODELS.items()},
    "damper:choi": lambda: mrcontrol.closed_loop("skyhook", damper=ChoiPolynomialDamper()),
    # Bouc-Wen is stiff (python-control's LSODA is its engine): at a 1 ms step a
    # force controller or 0 A diverges after 30 ms, the largest current stays finite.
    "damper:bouc_wen_block": lambda: mrcontrol.closed_loop(
        "constant_max", damper=bouc_wen_damper(), tyre="unilateral"),
    "damper:branched": lambda: mrcontrol.closed_loop(
        "skyhook", damper=BranchedDamper(ChoiPolynomialDamper(), AccelerationBranch(2e-3))),
    "damper:block": lambda: mrcontrol.closed_loop("fuzzy", damper=mr_damper()),
    "damper:user": lambda: mrcontrol.closed_loop("skyhook", damper=Viscous()),
    "faults": lambda: mrcontrol.closed_loop("hybrid", faults=_every_fault()),
    "faults+failsafe": lambda: mrcontrol.closed_loop(
        "skyhook", faults=[faults.sensor_dropout("v_s", 0.02, 0.015), faults.mr_effect_lost(0.04)],
        failsafe=mrcontrol.failsafe()),
    "sampled+driver_lag": lambda: mrcontrol.closed_loop(
        "add", sample_time=2e-3, driver_time_constant=5e-3, sensor_bandwidth=50.0),
    "unilateral_tyre": lambda: mrcontrol.closed_loop("groundhook", tyre="unilateral"),
    "user_block": lambda: mrcontrol.closed_loop(_user_block()),
    "pid_renamed": lambda: mrcontrol.closed_loop(mrcontrol.pid_controller(kd=10.0, name="pd")),
}


def _outputs(system, **options):
    return mrcontrol.simulate(system, ROAD, DURATION, engine="numpy", step=1e-3,
                              **options).outputs


@pytest.mark.parametrize("case", sorted(LOOPS))
def test_a_loop_pickles_and_simulates_the_same(case):
    loop = LOOPS[case]()
    copy = pickle.loads(pickle.dumps(loop))
    assert copy is not loop and copy.output_labels == loop.output_labels
    assert copy.params == loop.params
    expected = _outputs(loop)
    assert np.all(np.isfinite(expected)) and np.ptp(expected[0]) > 0.0   # a real response
    np.testing.assert_array_equal(_outputs(copy), expected)


def test_per_simulation_parameters_reach_the_loaded_copy():
    loop = pickle.loads(pickle.dumps(mrcontrol.closed_loop("skyhook")))
    stiff = _outputs(loop, params={"controller_c_sky": 6000.0})
    assert not np.array_equal(stiff, _outputs(loop))
    np.testing.assert_array_equal(
        stiff, _outputs(mrcontrol.closed_loop("skyhook"), params={"controller_c_sky": 6000.0}))


def test_mr_quarter_car_pickles():
    car = mrcontrol.mr_quarter_car(ChoiPolynomialDamper("printed"))
    copy = pickle.loads(pickle.dumps(car))
    np.testing.assert_array_equal(_outputs(copy, inputs={"i_cmd": 1.0}),
                                  _outputs(car, inputs={"i_cmd": 1.0}))


@pytest.mark.parametrize("kind", ["block", "fault", "failsafe", "driver", "inverse"])
def test_a_block_pickles_with_its_declaration(kind):
    block = {"block": _user_block, "fault": lambda: faults.sensor_noise("a_s", 0.2),
             "failsafe": mrcontrol.failsafe,
             "driver": lambda: mrcontrol.damper.current_driver(time_constant=0.01),
             "inverse": lambda: mrcontrol.damper.damper_inverse(SpencerBoucWen())}[kind]()
    copy = pickle.loads(pickle.dumps(block))
    assert copy.mrcontrol.key == block.mrcontrol.key
    assert getattr(copy, "breakpoints", None) == getattr(block, "breakpoints", None)
    rng = np.random.default_rng(0)
    x, u = rng.uniform(0.1, 1.0, (block.nstates, 4)), rng.uniform(0.1, 1.0, (block.ninputs, 4))
    np.testing.assert_array_equal(copy.outfcn(0.1, x, u, copy.params),
                                  block.outfcn(0.1, x, u, block.params))
    if block.nstates:
        np.testing.assert_array_equal(copy.updfcn(0.1, x, u, copy.params),
                                      block.updfcn(0.1, x, u, block.params))
    # The rebuild travels too: a loaded block renames as the original does.
    assert mrcontrol.blocks.renamed(copy, "other").params.keys() == \
        mrcontrol.blocks.renamed(block, "other").params.keys()


def test_a_sampled_block_stays_sampled_after_loading():
    block = pickle.loads(pickle.dumps(mrcontrol.sampled(mrcontrol.skyhook(), 1e-3)))
    assert mrcontrol.blocks.sample_time(block) == 1e-3

import json

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import (
    Comparison,
    closed_loop,
    compare,
    plot_comparison,
    plot_improvements,
    rms,
    simulate,
    simulate_batch,
    skyhook,
    tune,
)
from mrcontrol.cli import main

SHORT_STEP = mrcontrol.step(0.1, 0.2)


@pytest.fixture(scope="module")
def result():
    return compare(["skyhook", "constant_0A"], SHORT_STEP, 0.8)


def test_compare_tabulates_every_controller_against_the_baseline(result):
    assert isinstance(result, Comparison)
    assert result.table.columns == ["passive", "skyhook", "constant_0A"]
    assert result.table.baseline == "passive"
    for name, resp in result.responses.items():
        assert result.table.values[name]["seat_acceleration"] == rms(resp, "a_p")
    change = result.improvement("skyhook")
    base = result.table.values["passive"]["seat_acceleration"]
    assert change["seat_acceleration"] == pytest.approx(
        100 * (result.table.values["skyhook"]["seat_acceleration"] - base) / base)
    data = json.loads(result.to_json())
    assert set(data["improvement_percent"]) == {"skyhook", "constant_0A"}
    assert "suspension travel RMS" in str(result)


def test_comparison_plots(result):
    cplt = plot_comparison(result)
    assert cplt.axes.shape == (3, 1)
    assert len(cplt.lines[1, 0]) == 3          # one seat-acceleration line each
    ax = plot_improvements(result)
    assert len(ax.patches) == 2 * len(result.table.metrics)


def test_baseline_is_added_for_a_name_or_a_dict():
    single = compare("constant_0A", SHORT_STEP, 0.3)
    assert single.table.columns == ["passive", "constant_0A"]
    named = compare({"soft": mrcontrol.constant_current(0.0)}, SHORT_STEP, 0.3)
    assert named.table.columns == ["passive", "soft"]


def test_batch_feeds_block_inputs_by_name():
    # A damper block whose inputs come in the other order must see the same
    # signals in the batched simulator as in interconnect.
    def force(t, x, u, p):
        i, v_rel = u[0], u[1]
        return np.reshape(1000.0 * v_rel * (1.0 + i), (1, *np.shape(v_rel)))

    damper = control.nlsys(None, force, inputs=["i", "v_rel"], outputs=["F_MR"],
                           name="damper")
    controller = mrcontrol.constant_current(2.0)
    road = mrcontrol.step(0.05, 0.05)
    reference = simulate(closed_loop(controller, damper=damper), road, 0.3)
    batch = simulate_batch(controller, road, 0.3, damper=damper)
    scale = np.abs(reference.outputs["a_p"]).max()
    assert np.abs(batch["a_p"][0] - reference.outputs["a_p"]).max() <= 2e-3 * scale


def test_compare_bad_input():
    with pytest.raises(ValueError, match="unknown controller 'skyhok'.*available"):
        compare(["skyhok"], SHORT_STEP, 0.5)
    with pytest.raises(ValueError, match="baseline 'ideal'"):
        compare({"a": None}, SHORT_STEP, 0.5, baseline="ideal")
    with pytest.raises(ValueError, match="duration"):
        compare(["passive"], SHORT_STEP, -1.0)
    bad = control.nlsys(None, lambda t, x, u, p: u[:1], inputs=["v_s", "v_wheel"],
                        outputs=["F_desired"], name="controller")
    with pytest.raises(ValueError, match=r"reads \['v_wheel'\].*available signals are x_p"):
        closed_loop(bad)
    wrong = control.nlsys(None, lambda t, x, u, p: u[:1], inputs=["v_s"], outputs=["force"])
    with pytest.raises(ValueError, match="'F_desired' .* or 'i_cmd'"):
        closed_loop(wrong)


@pytest.mark.parametrize("controller", [None, "skyhook", "fuzzy"])
def test_batched_simulation_agrees_with_simulate(controller):
    block = mrcontrol.make_controller(controller) if controller else None
    reference = simulate(closed_loop(block), SHORT_STEP, 0.8)
    batch = simulate_batch(block, SHORT_STEP, 0.8)
    np.testing.assert_allclose(batch.time, reference.time, atol=1e-12)
    for name in ("a_p", "x_s", "suspension_travel", "F_MR"):
        scale = np.abs(reference.outputs[name]).max()
        # RK4 at 0.5 ms (error ~h^4) against RK45 at rtol 1e-6: they agree
        # to ~1e-4 of the signal's range; the switching of the damper curve
        # at piston-velocity reversals dominates what is left.
        assert np.abs(batch[name][0] - reference.outputs[name]).max() <= 2e-3 * scale


def test_batch_columns_are_independent_scenarios():
    c_sky = np.array([1000.0, 3000.0, 6000.0])
    batch = simulate_batch(skyhook(), SHORT_STEP, 0.5, block_params={"controller_c_sky": c_sky})
    assert batch.size == 3
    for k, value in enumerate(c_sky):
        single = simulate_batch(skyhook(value), SHORT_STEP, 0.5)
        np.testing.assert_allclose(batch["a_p"][k], single["a_p"][0], rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="unknown parameter"):
        simulate_batch(skyhook(), SHORT_STEP, 0.5, block_params={"controller_c": 1.0})
    with pytest.raises(ValueError, match="multiple of step"):
        simulate_batch(skyhook(), SHORT_STEP, 0.5, dt=7e-4)


def test_tune_finds_a_better_skyhook_on_a_short_road():
    result = tune(skyhook(500.0), {"c_sky": (500.0, 8000.0)}, SHORT_STEP, 0.5,
                  maxiter=2, popsize=4, seed=1)
    assert 500.0 <= result.parameters["c_sky"] <= 8000.0
    assert result.block_params == {"controller_c_sky": result.parameters["c_sky"]}
    assert result.ratios["seat_acceleration"] < 1.0
    with pytest.raises(ValueError, match="has no parameter 'gain'.*c_sky"):
        tune(skyhook(), {"gain": (0, 1)}, SHORT_STEP, 0.8)
    with pytest.raises(ValueError, match="low < high"):
        tune(skyhook(), {"c_sky": (5.0, 1.0)}, SHORT_STEP, 0.8)


def test_cli_compare_json(capsys):
    assert main(["compare", "--controllers", "passive,skyhook", "--duration", "0.6",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["values"]) == {"passive", "skyhook"}
    assert main(["compare", "--controllers", "nope"]) == 2
    assert "available controllers" in capsys.readouterr().err
    assert main(["compare", "--controllers", "passive", "--duration", "-1"]) == 2
    assert "duration" in capsys.readouterr().err

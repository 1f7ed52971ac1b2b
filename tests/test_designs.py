"""The stored tuned designs are what the tuning reproduces (slow: run by CI with -m slow)."""

import pytest

import mrcontrol


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(mrcontrol.paper.TUNED_DESIGNS))
def test_tuned_designs_are_reproduced_by_their_tuning(name):
    # Differential evolution with seed 0 on the batched engine: the same
    # candidates in the same order, so the same optimum, to rounding.
    result = mrcontrol.paper.tune_for_paper(name)
    for key, value in mrcontrol.paper.TUNED_DESIGNS[name].items():
        assert result.parameters[key] == pytest.approx(value, rel=1e-6)
    # ... and it keeps travel and tyre load below the passive car's.
    assert result.ratios["rms:suspension_travel"] < 1.0 and result.ratios["rms:tyre_force"] < 1.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["add", "skyhook", "hybrid"])
def test_road_designs_are_reproduced_by_their_tuning(name):
    # tune_for_roads with its defaults (sh_add too takes about 2 minutes and
    # groundhook is at its bound; both are stored by the same call).
    result = mrcontrol.paper.tune_for_roads(name)
    for key, value in mrcontrol.paper.ROAD_DESIGNS[name].items():
        assert result["parameters"][key] == pytest.approx(value, rel=1e-6)
    assert result["ratios"]["a_w"] < 1.0
    assert result["ratios"]["rms:suspension_travel"] < 1.0
    assert result["ratios"]["rms:tyre_force"] < 1.0


def test_design_sets_build_their_controllers():
    from mrcontrol.paper import DESIGN_SETS, tuned_controller
    assert set(DESIGN_SETS) == {"paper_step", "iso_c"}
    block = tuned_controller("sh_add", design="iso_c")
    design = DESIGN_SETS["iso_c"]["sh_add"]
    assert block.params["controller_alpha"] == design["alpha"]
    assert block.params["controller_width"] == 0.0
    assert tuned_controller("skyhook").params["controller_c_sky"] == \
        DESIGN_SETS["paper_step"]["skyhook"]["c_sky"]
    with pytest.raises(ValueError, match="design"):
        tuned_controller("skyhook", design="iso_z")
    with pytest.raises(ValueError, match="name"):
        tuned_controller("fuzzy", design="iso_c")
    with pytest.raises(ValueError, match="name"):
        mrcontrol.paper.tune_for_roads("lqr")

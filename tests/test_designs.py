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

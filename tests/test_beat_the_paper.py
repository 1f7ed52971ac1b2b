"""The tuned designs of ``mrcontrol tune`` against the paper's fuzzy controller.

This is a correctness claim about the designs in ``TUNED_DESIGNS``, checked with
:func:`mrcontrol.simulate` of each interconnected closed loop on its own (the
default engine: fixed-step RK4 at 1 ms on JAX, or numpy), not with the batches of
scenarios the tuner ran.
"""

import pytest

import mrcontrol
from mrcontrol import rms, simulate
from mrcontrol.paper import PAPER_TABLE3, tuned_closed_loop


@pytest.fixture(scope="module")
def passive():
    return simulate(mrcontrol.quarter_car(), mrcontrol.paper_step(), 4.0)


@pytest.fixture(scope="module")
def tuned_skyhook():
    return simulate(tuned_closed_loop("skyhook"), mrcontrol.paper_step(), 4.0)


def _change(resp, reference, name):
    return 100.0 * (rms(resp, name) / rms(reference, name) - 1.0)


def test_tuned_skyhook_cuts_seat_acceleration_by_45_percent(passive, tuned_skyhook):
    assert _change(tuned_skyhook, passive, "a_p") <= -45.0
    # ... while suspension travel and dynamic tyre force are no worse.
    assert rms(tuned_skyhook, "suspension_travel") <= rms(passive, "suspension_travel")
    assert rms(tuned_skyhook, "tyre_force") <= rms(passive, "tyre_force")
    # The paper's fuzzy controller reached -28.84 %.
    assert _change(tuned_skyhook, passive, "a_p") < PAPER_TABLE3["improvement_percent"][
        "rms:a_p"]


def test_tuned_fuzzy_beats_the_papers_fuzzy_design(passive):
    tuned = simulate(tuned_closed_loop("fuzzy"), mrcontrol.paper_step(), 4.0)
    # The default design reproduces the paper's -28.84 % to within 3 points
    # (tests/test_paper.py); the tuned one is at least 10 points better.
    printed = PAPER_TABLE3["improvement_percent"]["rms:a_p"]
    assert _change(tuned, passive, "a_p") < printed - 10.0
    assert rms(tuned, "suspension_travel") <= rms(passive, "suspension_travel")
    assert rms(tuned, "tyre_force") <= rms(passive, "tyre_force")


def test_unknown_tuned_design():
    with pytest.raises(ValueError, match="tuned design.*'skyhook', 'fuzzy'"):
        mrcontrol.paper.tuned_controller("pid")

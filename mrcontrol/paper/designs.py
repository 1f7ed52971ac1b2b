"""Tuned controllers that beat the paper on its own step.

:func:`tune_for_paper` optimises a controller of the toolbox on the paper's
car and step (:func:`mrcontrol.paper.paper_damper`, no current-driver lag) for
seat comfort, holding suspension travel and dynamic tyre force RMS to the
passive car's (:func:`mrcontrol.tune`). :data:`TUNED_DESIGNS` holds the
parameters it found, so that ``mrcontrol tune NAME`` reproduces them and the
tests can check the claim with :func:`mrcontrol.simulate`.
"""

from __future__ import annotations

from ..blocks.checks import choice
from ..controllers.paper_fuzzy import paper_controller
from ..controllers.semiactive import sh_add, skyhook
from ..studies.tuning import tune
from .scenario import PAPER_DURATION, paper_closed_loop, paper_damper, paper_step

__all__ = ["TUNING_SETUPS", "TUNED_DESIGNS", "TUNING_STEP", "tuned_controller",
           "tuned_closed_loop", "tune_for_paper"]

#: Controller factories and parameter bounds searched by :func:`tune_for_paper`.
TUNING_SETUPS = {
    "skyhook": (skyhook, {"c_sky": (500.0, 12000.0)}),
    "sh_add": (sh_add, {"alpha": (2.0, 40.0)}),
    "fuzzy": (paper_controller, {"vs_scale": (0.05, 1.0), "vrel_scale": (0.1, 2.0),
                                 "force_scale": (500.0, 8000.0)}),
}

#: Fixed integration step (s) of :func:`tune_for_paper`: 0.5 ms, at which
#: :data:`TUNED_DESIGNS` were found (the engines' default step before it
#: became 1 ms); differential evolution follows the exact cost values, so
#: another step leads it to another (equally good) optimum.
TUNING_STEP = 5e-4

#: Parameters found by ``mrcontrol tune NAME`` (differential evolution,
#: seed 0, the options of :func:`tune_for_paper`).
TUNED_DESIGNS = {
    "skyhook": {"c_sky": 4944.623282947412},
    "fuzzy": {"vs_scale": 0.22238370140414432, "vrel_scale": 1.58037835276596,
              "force_scale": 4451.9447771642},
}


def tuned_controller(name):
    """A controller with the parameters of :data:`TUNED_DESIGNS`.

    Parameters
    ----------
    name : str
        ``"skyhook"`` or ``"fuzzy"``.

    Returns
    -------
    control.NonlinearIOSystem

    Raises
    ------
    ValueError
        If ``name`` has no tuned design.
    """
    choice(name, "name (a tuned design)", tuple(TUNED_DESIGNS))
    factory, _ = TUNING_SETUPS[name]
    return factory(**TUNED_DESIGNS[name])


def tune_for_paper(name, *, maxiter=None, popsize=6, seed=0):
    """Tune a controller on the paper's car and step.

    Parameters
    ----------
    name : str
        A key of :data:`TUNING_SETUPS`.
    maxiter : int, optional
        Generations of differential evolution (8 for one parameter, 10 for
        more by default).
    popsize : int, optional
        Population size multiplier.
    seed : int, optional
        Random seed (results are reproducible).

    Returns
    -------
    TuningResult

    Notes
    -----
    The simulations run at :data:`TUNING_STEP` (0.5 ms), the step at which
    :data:`TUNED_DESIGNS` were found.
    """
    choice(name, "name (a tuning setup)", tuple(TUNING_SETUPS))
    factory, bounds = TUNING_SETUPS[name]
    if maxiter is None:
        maxiter = 8 if len(bounds) == 1 else 10
    return tune(factory(), bounds, paper_step(), PAPER_DURATION, damper=paper_damper(),
                maxiter=maxiter, popsize=popsize, seed=seed, step=TUNING_STEP)


def tuned_closed_loop(name):
    """The paper's car with a tuned controller (see :func:`tuned_controller`).

    Parameters
    ----------
    name : str
        A key of :data:`TUNED_DESIGNS`.

    Returns
    -------
    control.InterconnectedSystem
    """
    return paper_closed_loop(tuned_controller(name))

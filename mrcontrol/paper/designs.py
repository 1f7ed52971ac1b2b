"""Tuned controllers that beat the paper on its own step.

:func:`tune_for_paper` optimises a controller of the toolbox on the paper's
car and step (:func:`mrcontrol.paper.paper_damper`, no current-driver lag) for
seat comfort, holding suspension travel and dynamic tyre force RMS to the
passive car's (:func:`mrcontrol.tune`). :data:`TUNED_DESIGNS` holds the
parameters it found, so that ``mrcontrol tune NAME`` reproduces them and the
tests can check the claim with :func:`mrcontrol.simulate`.

A design tuned on one 0.1 m step is not the design for a random road.
:func:`tune_for_roads` tunes a law on a short batch of ISO 8608 class C
roads instead, for the mean ISO 2631-1 ``a_w`` of the seat, and
:data:`ROAD_DESIGNS` stores what it found; the design sets are named in
:data:`DESIGN_SETS` (``"paper_step"``, ``"iso_c"``), and
``tuned_controller(name, design="iso_c")`` builds one.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from ..blocks.checks import choice, integer, positive, real, sequence
from ..controllers.paper_fuzzy import paper_controller
from ..controllers.semiactive import (
    add_controller,
    groundhook,
    hybrid_skyhook_groundhook,
    sh_add,
    skyhook,
)
from ..engine.batch import simulate_batch
from ..loop.closedloop import closed_loop
from ..metrics.registry import evaluate_metric
from ..roads.iso8608 import iso8608_road
from ..studies.tuning import tune
from .scenario import PAPER_DURATION, paper_closed_loop, paper_damper, paper_step

__all__ = ["TUNING_SETUPS", "TUNED_DESIGNS", "TUNING_STEP", "ROAD_TUNING_SETUPS",
           "ROAD_TUNING_ROADS", "ROAD_DESIGNS", "DESIGN_SETS", "tuned_controller",
           "tuned_closed_loop", "tune_for_paper", "tune_for_roads", "road_tuning_roads"]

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


#: Controller factories and parameter bounds searched by :func:`tune_for_roads`.
#: The on-off laws switch exactly (``width=0``) on the fixed-step engines.
ROAD_TUNING_SETUPS = {
    "add": (add_controller, {"i_max": (0.25, 2.0)}, {"width": 0.0}),
    "sh_add": (sh_add, {"alpha": (2.0, 40.0), "i_max": (0.25, 2.0)}, {"width": 0.0}),
    "skyhook": (skyhook, {"c_sky": (500.0, 12000.0)}, {}),
    "groundhook": (groundhook, {"c_ground": (100.0, 8000.0)}, {}),
    "hybrid": (hybrid_skyhook_groundhook, {"gain": (500.0, 12000.0), "alpha": (0.0, 1.0)}, {}),
}

#: The road batch of :func:`tune_for_roads`: ISO 8608 class C at these
#: speeds (m/s) and seeds, for this long (s). The seeds differ from those
#: of ``benchmarks/add_random_roads.py`` (0, 1, 2), which judges the designs.
ROAD_TUNING_ROADS = {"road_class": "C", "speeds": (10.0, 20.0), "seeds": (10, 11),
                     "duration": 10.0}

#: Parameters found by :func:`tune_for_roads` (differential evolution, seed
#: 0, its defaults) on :data:`ROAD_TUNING_ROADS`, fixed options included.
#: Groundhook's optimum is its lower bound (the damper near 0 A), and the
#: hybrid law's is pure skyhook (``alpha`` = 1).
ROAD_DESIGNS = {
    "add": {"width": 0.0, "i_max": 1.96284843050989},
    "sh_add": {"width": 0.0, "alpha": 2.874495400768538, "i_max": 1.9858080760206014},
    "skyhook": {"c_sky": 3351.821248888438},
    "groundhook": {"c_ground": 112.02738157399335},
    "hybrid": {"gain": 3506.439000174476, "alpha": 0.999417221922102},
}

#: The stored design sets by name: tuned on the paper's step, or on ISO C roads.
DESIGN_SETS = {"paper_step": TUNED_DESIGNS, "iso_c": ROAD_DESIGNS}


def tuned_controller(name, design="paper_step"):
    """A controller with the parameters of a stored design set.

    Parameters
    ----------
    name : str
        A controller of the design set: ``"skyhook"`` or ``"fuzzy"`` for
        ``"paper_step"`` (:data:`TUNED_DESIGNS`); a key of
        :data:`ROAD_DESIGNS` for ``"iso_c"``.
    design : {"paper_step", "iso_c"}, optional
        The design set (:data:`DESIGN_SETS`); default the paper's step.

    Returns
    -------
    control.NonlinearIOSystem

    Raises
    ------
    ValueError
        If ``design`` is unknown or ``name`` has no design in it.
    """
    choice(design, "design", tuple(DESIGN_SETS))
    designs = DESIGN_SETS[design]
    choice(name, f"name (a tuned design of {design!r})", tuple(designs))
    factory = TUNING_SETUPS[name][0] if design == "paper_step" else ROAD_TUNING_SETUPS[name][0]
    return factory(**designs[name])


def road_tuning_roads(road_class=None, speeds=None, seeds=None, duration=None):
    """The ISO 8608 roads of :func:`tune_for_roads` (:data:`ROAD_TUNING_ROADS` by default).

    Parameters
    ----------
    road_class : str, optional
        ISO 8608 class.
    speeds : sequence of float, optional
        Speeds (m/s), > 0.
    seeds : sequence of int, optional
        Seeds of the roads' phases.
    duration : float, optional
        Simulated time (s), > 0; each road is as long as the distance driven.

    Returns
    -------
    roads : list of Road
        One road per (speed, seed), speeds outermost.
    duration : float
    """
    spec = ROAD_TUNING_ROADS
    road_class = spec["road_class"] if road_class is None else road_class
    speeds = [positive(v, "speeds")
              for v in sequence(spec["speeds"] if speeds is None else speeds, "speeds")]
    seeds = [integer(k, "seeds", low=0)
             for k in sequence(spec["seeds"] if seeds is None else seeds, "seeds")]
    duration = positive(spec["duration"] if duration is None else duration, "duration")
    if not speeds or not seeds:
        raise ValueError("speeds and seeds must not be empty")
    return [iso8608_road(road_class, v, v * duration, seed=k) for v in speeds
            for k in seeds], duration


def _road_metrics(loop, roads, duration, columns=1, params=None, step=None):
    """``a_w``, travel and tyre-force RMS, shape ``(columns, len(roads))``."""
    response = simulate_batch(loop, list(roads) * columns, duration, params=params,
                              outputs=["a_p", "suspension_travel", "tyre_force"], step=step)
    return {k: np.atleast_1d(evaluate_metric(response, k)).reshape(columns, len(roads))
            for k in ("a_w", "rms:suspension_travel", "rms:tyre_force")}


def tune_for_roads(name, *, roads=None, duration=None, maxiter=8, popsize=6, seed=0,
                   penalty=100.0, step=None):
    """Tune a controller for comfort on a batch of random roads.

    Minimises the mean over the roads of the seat's ISO 2631-1 ``a_w``
    over the passive car's, with suspension travel and tyre force RMS held
    to the passive car's road by road (squared excess times ``penalty``),
    by differential evolution; each generation is one batched simulation of
    every candidate on every road (:func:`mrcontrol.simulate_batch`).

    Parameters
    ----------
    name : str
        A key of :data:`ROAD_TUNING_SETUPS`.
    roads : list of Road, optional
        The roads; :func:`road_tuning_roads` by default (then ``duration``
        defaults to its duration).
    duration : float, optional
        Simulated time (s), > 0.
    maxiter, popsize, seed : int, optional
        Generations, population multiplier and seed of
        :func:`scipy.optimize.differential_evolution`.
    penalty : float, optional
        Weight of a constraint's squared excess, >= 0.
    step : float, optional
        Integration step (s); by default the one the controller declares.

    Returns
    -------
    dict
        ``parameters`` (the design, fixed options included, for the
        factory), ``objective``, ``ratios`` (mean ``a_w``, travel and tyre
        ratios to the passive car) and ``optimizer`` (scipy's result).
    """
    choice(name, "name (a road tuning setup)", tuple(ROAD_TUNING_SETUPS))
    if roads is None:
        roads, default = road_tuning_roads()
        duration = default if duration is None else duration
    if duration is None:
        raise ValueError("duration must be given with roads")
    duration = positive(duration, "duration")
    penalty = real(penalty, "penalty", low=0.0)
    factory, bounds, fixed = ROAD_TUNING_SETUPS[name]
    loop = closed_loop(factory(**fixed))
    passive = _road_metrics(closed_loop(None), roads, duration)

    def ratios(x):
        x = np.atleast_2d(np.asarray(x, dtype=float).T).T       # (parameters, candidates)
        n = x.shape[1]
        params = {f"controller_{key}": np.repeat(x[k], len(roads))
                  for k, key in enumerate(bounds)}
        values = _road_metrics(loop, roads, duration, n, params, step)
        return {k: v / passive[k] for k, v in values.items()}

    def of_ratios(r):
        excess = sum(np.maximum(r[k] - 1.0, 0.0) ** 2 for k in r if k != "a_w")
        return np.mean(r["a_w"] + penalty * excess, axis=1)

    def objective(x):
        return of_ratios(ratios(x))

    found = scipy.optimize.differential_evolution(
        objective, list(bounds.values()), vectorized=True, updating="deferred",
        maxiter=maxiter, popsize=popsize, seed=seed, polish=False, tol=0.0)
    best = np.atleast_1d(found.x)
    r = ratios(best[:, None])
    return {"parameters": {**fixed, **{k: float(v) for k, v in zip(bounds, best)}},
            "objective": float(of_ratios(r)[0]),
            "ratios": {k: float(v.mean()) for k, v in r.items()}, "optimizer": found}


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

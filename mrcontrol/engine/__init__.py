"""The simulation engines: one evaluation of any interconnect, run three ways.

:mod:`.graph` reads the evaluation order from an interconnect's own
connection maps and its blocks' direct feedthrough; :mod:`.core` holds the
one right-hand side and the Runge-Kutta step on a breakpoint-aligned grid,
:mod:`.solvers` the fixed-step schemes (Butcher tableaux: RK4 and others; a
Rosenbrock tableau, ROS3, for systems with stiff blocks);
:mod:`.prepare` checks the public arguments before anything runs and builds
the one problem every engine runs: :mod:`.backends` with numpy or compiled
with JAX, :mod:`.reference` with python-control's adaptive solver between
the problem's breakpoints; :mod:`.response` turns any engine's arrays into
the same response. :mod:`.simulation` and :mod:`.batch` are the front
doors, :func:`simulate` (one scenario, any engine) and
:func:`simulate_batch` (many, numpy or JAX). :mod:`.guards` refuses work
too large to run (:func:`check_work`) and bad solver options before
anything runs; :mod:`.convergence` checks a fixed step by halving it
(:func:`step_convergence`).
"""

from .backends import ENGINES, available_engines
from .batch import simulate_batch
from .convergence import StepConvergence, step_convergence
from .graph import AlgebraicLoopError, sampled_blocks, stiff_states, system_graph
from .guards import check_work
from .simulation import DEFAULT_SOLVER_OPTIONS, simulate
from .solvers import SOLVERS, ButcherTableau, RosenbrockTableau, get_solver

__all__ = ["simulate", "simulate_batch", "DEFAULT_SOLVER_OPTIONS", "ENGINES",
           "available_engines", "system_graph", "sampled_blocks", "AlgebraicLoopError",
           "SOLVERS", "ButcherTableau", "RosenbrockTableau", "get_solver", "stiff_states",
           "check_work", "step_convergence", "StepConvergence"]

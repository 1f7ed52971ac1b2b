"""The simulation engines: one evaluation of any interconnect, run three ways.

:mod:`.graph` reads the evaluation order from an interconnect's own
connection maps and its blocks' direct feedthrough; :mod:`.core` holds the
one right-hand side and the RK4 scheme on a breakpoint-aligned grid;
:mod:`.backends` runs it with numpy or compiled with JAX; :mod:`.prepare`
checks the public arguments before anything runs; :mod:`.simulate` and
:mod:`.batch` are the front doors, :func:`simulate` (one scenario) and
:func:`simulate_batch` (many).
"""

from .backends import ENGINES, available_engines
from .batch import simulate_batch
from .graph import AlgebraicLoopError, sampled_blocks, system_graph
from .simulation import DEFAULT_SOLVER_OPTIONS, simulate

__all__ = ["simulate", "simulate_batch", "DEFAULT_SOLVER_OPTIONS", "ENGINES", "available_engines", "system_graph",
           "sampled_blocks", "AlgebraicLoopError"]

"""The wired loop: the semi-active quarter car, its faults and its fail-safe.

:mod:`.closedloop` wires plant, sensors, controller, inverse model, current
driver and damper (:func:`closed_loop`, the one wiring of the loop),
:mod:`.parts` builds its parts, :mod:`.faults` offers fault blocks to insert
(``closed_loop(faults=[...])``), :mod:`.fault_blocks` is how they are
built, and :mod:`.safety` (:func:`failsafe`) supervises the command.
"""

from . import closedloop, fault_blocks, faults, parts, safety  # noqa: F401  (modules)
from .closedloop import *  # noqa: F403
from .faults import *  # noqa: F403
from .safety import *  # noqa: F403

__all__ = [*closedloop.__all__, *safety.__all__, *faults.__all__]

"""The vehicle model: the quarter car with a passenger seat, its parameters, its signals.

:mod:`.plant` (the 3-DOF quarter car as a block, its linear passive model),
:mod:`.params` (:class:`QuarterCarParams`, SI units) and :mod:`.signals`
(every signal's name, meaning and unit, and what a controller may read).
"""

from . import params, plant, signals
from .params import *  # noqa: F403
from .plant import *  # noqa: F403
from .signals import *  # noqa: F403

__all__ = [*params.__all__, *plant.__all__, *signals.__all__]

"""Everything about the source paper: its scenario, damper, controller, Table 3 and beyond.

:mod:`.controller` (the fuzzy controller of its Section IV and Table 2, as a
Mamdani system and as a block), :mod:`.scenario` (its step, a bump, its
damper and its semi-active car), :mod:`.table` (its Table 3 as printed and
reproduced) and :mod:`.designs` (tuned controllers that beat it on its own
step).

The entry points used most are also exported by the root package as
documented conveniences: :func:`mrcontrol.paper_step`,
:func:`mrcontrol.paper_bump`, :func:`mrcontrol.paper_damper`,
:func:`mrcontrol.paper_closed_loop`, :data:`mrcontrol.PAPER_DURATION`,
:data:`mrcontrol.PAPER_DT` and the block :func:`mrcontrol.fuzzy_controller`.
"""

from . import controller, designs, scenario, table
from .controller import *  # noqa: F403
from .designs import *  # noqa: F403
from .scenario import *  # noqa: F403
from .table import *  # noqa: F403

__all__ = [*scenario.__all__, *controller.__all__, *table.__all__, *designs.__all__]

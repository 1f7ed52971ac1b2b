"""Everything about the source paper: its scenario, controller, Table 3 and beyond.

:mod:`.scenario` (its step, a bump, its damper and its semi-active car),
:mod:`.table` (its Table 3 as printed and reproduced) and :mod:`.designs`
(tuned controllers that beat it on its own step). Its fuzzy controller (the
rule table of its Table 2, as a Mamdani system and as a block) is a
controller like the others, :mod:`mrcontrol.controllers.paper_fuzzy`, and is
re-exported here.
"""

from ..controllers import paper_fuzzy
from ..controllers.paper_fuzzy import *  # noqa: F403
from . import designs, scenario, table
from .designs import *  # noqa: F403
from .scenario import *  # noqa: F403
from .table import *  # noqa: F403

__all__ = [*scenario.__all__, *paper_fuzzy.__all__, *table.__all__, *designs.__all__]

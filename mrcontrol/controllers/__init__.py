"""Semi-active controllers as python-control blocks.

:mod:`.semiactive` (constant current, skyhook family, groundhook, hybrid,
ADD, SH-ADD), :mod:`.linear` (PID, clipped-optimal LQR), :mod:`.paper_fuzzy`
(the source paper's Mamdani controller, built with :mod:`mrcontrol.fuzzy`) and
:mod:`.registry` (controllers by name).
"""

from . import linear, paper_fuzzy, registry, semiactive
from .linear import *  # noqa: F403
from .paper_fuzzy import *  # noqa: F403
from .registry import *  # noqa: F403
from .semiactive import *  # noqa: F403

__all__ = [*semiactive.__all__, *linear.__all__, *paper_fuzzy.__all__, *registry.__all__]

"""MR-damper models and python-control blocks.

Choi polynomial model (paper eqs. 1-4) with inverse and out-of-range policy,
the filtered-acceleration branch mechanism, Spencer's modified Bouc-Wen
model, the damper / driver / inverse blocks, the quarter car with a damper,
and hysteresis figures.
"""

from . import blocks, boucwen, branch, car, choi, plotting
from .blocks import *  # noqa: F403
from .boucwen import *  # noqa: F403
from .branch import *  # noqa: F403
from .car import *  # noqa: F403
from .choi import *  # noqa: F403
from .plotting import *  # noqa: F403

__all__ = [
    *choi.__all__,
    *branch.__all__,
    *blocks.__all__,
    *boucwen.__all__,
    *car.__all__,
    *plotting.__all__,
]

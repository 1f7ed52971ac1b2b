"""MR-damper models and python-control blocks.

The damper-model protocol :class:`DamperModel`, the Choi polynomial model
(paper eqs. 1-4) with inverse and out-of-range policy, the
filtered-acceleration branch mechanism, Spencer's modified Bouc-Wen model
with its inverse, the damper / driver / inverse blocks, and hysteresis
figures.
"""

from . import blocks, boucwen, branch, choi, coefficients, model, plotting
from .blocks import *  # noqa: F403
from .boucwen import *  # noqa: F403
from .branch import *  # noqa: F403
from .choi import *  # noqa: F403
from .coefficients import *  # noqa: F403
from .model import *  # noqa: F403
from .plotting import *  # noqa: F403

__all__ = [
    *model.__all__,
    *coefficients.__all__,
    *choi.__all__,
    *branch.__all__,
    *blocks.__all__,
    *boucwen.__all__,
    *plotting.__all__,
]

"""MR-damper models and python-control blocks.

The damper-model protocol :class:`DamperModel`, the Choi polynomial model
(paper eqs. 1-4) with inverse and out-of-range policy, the
filtered-acceleration branch mechanism, Spencer's modified Bouc-Wen model
with its inverse, the hyperbolic-tangent model, the damper / driver /
inverse blocks, hysteresis figures, a virtual test rig and the
identification of a model from test data.
"""

from . import blocks, boucwen, branch, choi, coefficients, identify, model, plotting, rig, tanh
from .blocks import *  # noqa: F403
from .boucwen import *  # noqa: F403
from .branch import *  # noqa: F403
from .choi import *  # noqa: F403
from .coefficients import *  # noqa: F403
from .identify import *  # noqa: F403
from .model import *  # noqa: F403
from .plotting import *  # noqa: F403
from .rig import *  # noqa: F403
from .tanh import *  # noqa: F403

__all__ = [
    *model.__all__,
    *coefficients.__all__,
    *choi.__all__,
    *branch.__all__,
    *blocks.__all__,
    *boucwen.__all__,
    *plotting.__all__,
    *tanh.__all__,
    *rig.__all__,
    *identify.__all__,
]

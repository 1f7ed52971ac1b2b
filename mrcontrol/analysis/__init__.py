"""Analysis: linear modes and transmissibility, the loop's frequency response, gradients, plots.

:mod:`.linear` (modes and transmissibility of the passive car),
:mod:`.frequency` (the amplitude-dependent frequency response of the
semi-active loop), :mod:`.loop_plot` (its gains drawn over the linear
car's), :mod:`.gradient` (derivatives of a metric through the
JAX engine), :mod:`.optimal` (the clairvoyant semi-active optimum),
:mod:`.bound` (the active lower bound), :mod:`.objectives` (metrics as
differentiable objectives) and :mod:`.plotting` (time responses, controller
colours).
"""

from . import (  # noqa: F401  (modules)
    bound,
    frequency,
    gradient,
    linear,
    loop_plot,
    objectives,
    optimal,
    plotting,
)
from .bound import *  # noqa: F403
from .frequency import *  # noqa: F403
from .gradient import *  # noqa: F403
from .linear import *  # noqa: F403
from .loop_plot import *  # noqa: F403
from .optimal import *  # noqa: F403
from .plotting import *  # noqa: F403

__all__ = [*linear.__all__, *frequency.__all__, *loop_plot.__all__, *gradient.__all__,
           *plotting.__all__, *optimal.__all__, *bound.__all__]

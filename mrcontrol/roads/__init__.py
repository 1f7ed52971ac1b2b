"""Road inputs: profiles in time, ISO 8608 random roads in space, measured roads.

Every road is a :class:`Road`: a vectorised callable of time (m) that
declares its breakpoints and a step limit, plain data so that it pickles.
:mod:`.profiles` (step, bump, pothole, sine, chirp), :mod:`.iso8608` (random
roads of an ISO 8608 class, measured profiles).
"""

from . import iso8608, profiles
from .iso8608 import *  # noqa: F403
from .profiles import *  # noqa: F403

__all__ = [*profiles.__all__, *iso8608.__all__]

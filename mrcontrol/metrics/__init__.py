"""Measures of a response: RMS and peak, ISO 2631-1 comfort, road holding, the registry.

:mod:`.basic` (``rms``, ``peak``, tables), :mod:`.weighting` (ISO 2631-1
frequency weightings), :mod:`.comfort` (weighted RMS, VDV, MTVV, crest
factor), :mod:`.roadholding` (tyre load, lift-off, damper power) and
:mod:`.registry`, where every metric is known by one name.
"""

from . import basic, comfort, registry, roadholding, weighting
from .basic import *  # noqa: F403
from .comfort import *  # noqa: F403
from .registry import *  # noqa: F403
from .roadholding import *  # noqa: F403
from .weighting import *  # noqa: F403

__all__ = [*basic.__all__, *weighting.__all__, *comfort.__all__, *roadholding.__all__,
           *registry.__all__]

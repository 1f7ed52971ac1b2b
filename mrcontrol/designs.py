"""Deprecated alias of :mod:`mrcontrol.paper.designs`; importing it warns.

The tuned designs belong to the paper: write ``from mrcontrol.paper import
TUNED_DESIGNS`` (or ``mrcontrol.paper.tuned_closed_loop``, ...).
"""

from ._deprecation import warn_moved
from .paper.designs import *  # noqa: F403  (re-exported)
from .paper.designs import __all__  # noqa: F401

warn_moved("mrcontrol.designs", "mrcontrol.paper")

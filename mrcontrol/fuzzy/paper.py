"""Deprecated: the paper's fuzzy controller moved to :mod:`mrcontrol.paper`.

``from mrcontrol.fuzzy.paper import paper_fuzzy_system`` still works, with a
:class:`DeprecationWarning`; the names are defined in
:mod:`mrcontrol.paper.controller`.
"""

from .._deprecation import warn_moved
from ..paper.controller import (  # noqa: F401  (re-exported)
    PAPER_INPUT_LABELS,
    PAPER_OUTPUT_LABELS,
    PAPER_RULE_TABLE,
    fuzzy_controller,
    paper_fuzzy_system,
)

__all__ = ["PAPER_INPUT_LABELS", "PAPER_OUTPUT_LABELS", "PAPER_RULE_TABLE",
           "paper_fuzzy_system", "fuzzy_controller"]

warn_moved("mrcontrol.fuzzy.paper", "mrcontrol.paper")

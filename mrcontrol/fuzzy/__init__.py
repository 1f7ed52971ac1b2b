"""Hand-written, vectorised, exact Mamdani fuzzy inference.

Modules: :mod:`.membership` (terms), :mod:`.variables` (linguistic
variables), :mod:`.rules` (rules and rule bases), :mod:`.inference`
(:class:`MamdaniSystem`), :mod:`.structure` (its declared, read-only
structure), :mod:`.firing` (rule firing), :mod:`.defuzz` (exact aggregation
and defuzzification, MATLAB's sampled variant), :mod:`.compiled` (numpy fast
paths), :mod:`.arrayeval` (the same exact centroid in any array namespace,
e.g. JAX), :mod:`.fis` (MATLAB ``.fis`` files) and :mod:`.plotting`
(figures).

A toolkit, namespaced like ``skfuzzy.control``: its names are imported from
``mrcontrol.fuzzy``, not from the root package. The source paper's controller
built with it (rule table, Mamdani system, block) is
:mod:`mrcontrol.controllers.paper_fuzzy`.
"""

from .defuzz import DEFUZZ_METHODS, defuzzify
from .fis import format_fis, parse_fis, read_fis, write_fis
from .inference import MamdaniSystem
from .membership import Gaussian, Gaussian2, MembershipFunction, Trapezoidal, Triangular
from .plotting import plot_membership, plot_rule_table, plot_surface
from .rules import Rule, RuleBase
from .structure import SystemStructure
from .variables import LinguisticVariable, evenly_spaced_triangles

__all__ = [
    "MembershipFunction", "Triangular", "Trapezoidal", "Gaussian", "Gaussian2",
    "LinguisticVariable", "evenly_spaced_triangles",
    "Rule", "RuleBase",
    "MamdaniSystem", "SystemStructure",
    "DEFUZZ_METHODS", "defuzzify",
    "read_fis", "write_fis", "parse_fis", "format_fis",
    "plot_membership", "plot_surface", "plot_rule_table",
]

"""Exact centroid written with array-API operations only (numpy, JAX, ...).

:class:`ArrayEvaluator` is what :meth:`MamdaniSystem.evaluate_array` runs: the
capped-segment centroid of :mod:`.compiled` (the same coefficients, from
:func:`~mrcontrol.fuzzy.compiled.centroid_table`) with every step an
elementwise operation of the inputs' array namespace ``xp``:

1. clamp each input into its universe (``xp.clip``);
2. memberships of each term (:meth:`MembershipFunction.array_values`);
3. each rule's strength: its clauses (``1 - mu`` for NOT, "don't care"
   skipped) combined with the t-norm (AND) or s-norm (OR), times its weight;
4. each output term's level, the max over its rules;
5. per capped-segment group, ``c = min`` of its terms' levels,
   ``t = clip(c, lo, hi) - lo`` and the area and moment polynomials
   ``a0 min(c, lo) + t (a1 + t (a2 + t a3))``; their sums give the centroid
   (the midpoint of the universe where the area is zero).

The loops over rules, terms and groups run once, when the function is traced:
under ``jax.jit`` the whole evaluation is one fused elementwise kernel (no
gather, no intermediate matrices), about 30 ns per point on one CPU core for
the paper's controller.  Nothing is written in place and nothing branches on
values, so it runs inside ``lax.scan`` and differentiates with ``jax.grad``
(piecewise polynomial).  Under JAX, ``minimum``, ``maximum`` and ``clip``
come from :func:`~mrcontrol.fuzzy.jaxops.derivative_friendly`: the same
values, with a one-select derivative each.  NaN inputs give NaN outputs.
"""

import numpy as np
from array_api_compat import array_namespace

from .compiled import centroid_table
from .jaxops import derivative_friendly
from .membership import MembershipFunction

__all__ = ["ArrayEvaluator"]


def _namespace(values):
    arrays = [v for v in values if not isinstance(v, (bool, int, float, complex))]
    return array_namespace(*arrays) if arrays else array_namespace(np.zeros(0))


class ArrayEvaluator:
    """The array-API evaluator of one system (see the module notes).

    Parameters
    ----------
    system : MamdaniSystem

    Raises
    ------
    ValueError
        If the system is outside the exact capped-segment centroid (the message
        names the feature).
    TypeError
        If an input term has no array-API form.
    """

    def __init__(self, system):
        st = system.structure()
        table, reason = centroid_table(st)
        if table is None:
            raise ValueError(f"evaluate_array does not support system {system.name!r}: it has "
                             f"{reason}; it needs one output, min implication, max "
                             "aggregation, centroid and piecewise-linear output terms that "
                             "overlap at most pairwise (use evaluate())")
        for var in st.inputs:
            for label, mf in var.terms.items():
                if type(mf).array_values is MembershipFunction.array_values:
                    raise TypeError(
                        f"evaluate_array does not support term {label!r} of input "
                        f"{var.name!r}: {type(mf).__name__} has no array-API form "
                        "(supported: trimf, trapmf, gaussmf, gauss2mf)")
        self.name = system.name
        self.inputs = st.inputs
        # rules: ((input, 0-based term, negated), ...), 'and'/'or', weight
        self.rules = [(tuple((i, abs(int(j)) - 1, j < 0) for i, j in enumerate(row) if j != 0),
                       "or" if is_or else "and", float(w))
                      for row, is_or, w in zip(st.antecedent, st.is_or, st.weight)]
        self.norms = {"and": st.and_method, "or": st.or_method}
        cons = st.consequent[:, 0]
        self.term_rules = [np.flatnonzero(cons == k + 1).tolist()
                           for k in range(len(st.outputs[0].terms))]
        # capped-segment groups whose terms all have rules (others contribute 0);
        # their coefficients at rounding level are zeros (centroid_table), which
        # _poly skips
        self.groups = [(key, float(lo), float(hi), a, m) for key, lo, hi, a, m in table.groups
                       if all(self.term_rules[k] for k in key)]
        self.midpoint = float(table.midpoint)

    def __call__(self, inputs, xp=None):
        """Output for `inputs` (a sequence, one per system input) in namespace `xp`."""
        if len(inputs) != len(self.inputs):
            raise TypeError(f"system {self.name!r} takes {len(self.inputs)} inputs "
                            f"{[v.name for v in self.inputs]}, got {len(inputs)}")
        # JAX: the same values, min/max/clip with one-select derivatives (.jaxops)
        xp = derivative_friendly(_namespace(inputs) if xp is None else xp)
        xs = [xp.asarray(x) for x in inputs]
        xs = [x if xp.isdtype(x.dtype, "real floating") else xp.astype(x, xp.float64)
              for x in xs]
        dtype = xp.result_type(*xs)
        xs = xp.broadcast_arrays(*[xp.astype(x, dtype) for x in xs])
        mu = [[mf.array_values(xp.clip(x, *var.universe), xp) for mf in var.terms.values()]
              for var, x in zip(self.inputs, xs)]
        strength = [self._strength(xp, mu, *rule) for rule in self.rules]
        alpha = [_reduce(xp.maximum, [strength[r] for r in rules]) if rules else None
                 for rules in self.term_rules]
        area = moment = xp.zeros_like(xs[0])
        levels = {}
        for key, lo, hi, a, m in self.groups:
            if key not in levels:
                levels[key] = _reduce(xp.minimum, [alpha[k] for k in key])
            c = levels[key]
            # levels are in [0, 1]: with lo = 0, min(c, lo) is 0 and the clip a min
            if lo == 0.0:
                t, c1 = (c if hi >= 1.0 else xp.minimum(c, hi)), None
            else:
                t, c1 = xp.clip(c, lo, hi) - lo, xp.minimum(c, lo)
            area = area + _poly(t, c1, a)
            moment = moment + _poly(t, c1, m)
        empty = ~(area > 0.0)
        out = xp.where(empty, xp.asarray(self.midpoint, dtype=dtype),
                       moment / xp.where(empty, xp.asarray(1.0, dtype=dtype), area))
        nan = _reduce(xp.logical_or, [xp.isnan(x) for x in xs])
        return xp.where(nan, xp.asarray(float("nan"), dtype=dtype), out)

    def _strength(self, xp, mu, clauses, kind, weight):
        """Firing strength of one rule."""
        values = [1.0 - mu[i][k] if neg else mu[i][k] for i, k, neg in clauses]
        norm = self.norms[kind]
        out = _reduce(lambda p, q: _combine(xp, norm, p, q), values)
        return out * weight if weight != 1.0 else out


def _reduce(op, values):
    """``op`` folded over a non-empty list."""
    out = values[0]
    for v in values[1:]:
        out = op(out, v)
    return out


def _poly(t, c1, coef):
    """``coef[0] c1 + t (coef[1] + t (coef[2] + t coef[3]))``, zero terms skipped."""
    k0, *ks = coef
    while ks and ks[-1] == 0.0:
        ks.pop()
    acc = None
    for k in reversed(ks):
        acc = k if acc is None else k + t * acc
    out = t * acc if acc is not None else 0.0 * t
    return out + k0 * c1 if (c1 is not None and k0 != 0.0) else out


def _combine(xp, op, p, q):
    """t-norm or s-norm of two clause arrays."""
    if op == "min":
        return xp.minimum(p, q)
    if op == "max":
        return xp.maximum(p, q)
    if op == "prod":
        return p * q
    return p + q - p * q                                     # probor

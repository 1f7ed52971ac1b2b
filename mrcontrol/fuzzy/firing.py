"""Rule firing and term reduction of a Mamdani system (numpy, vectorised).

:class:`RuleFiring` precomputes, from a
:class:`~mrcontrol.fuzzy.SystemStructure`, the row indices that turn each
input's memberships into clause values and the rule lists of every implied
term; :meth:`MamdaniSystem.fire` and :meth:`MamdaniSystem.term_levels` (and
through them every numpy path) use it.
"""

import numpy as np

__all__ = ["RuleFiring"]


def _probor(p, q, out=None):
    """Probabilistic OR ``p + q - p q``."""
    return np.subtract(p + q, p * q, out=out)


class RuleFiring:
    """Firing strengths and term levels for one system structure.

    Parameters
    ----------
    structure : SystemStructure
    """

    def __init__(self, structure):
        st = self.structure = structure
        and_idx, or_idx = np.flatnonzero(~st.is_or), np.flatnonzero(st.is_or)
        self._groups = [(g, op) for g, op in ((and_idx, st.and_method), (or_idx, "or"))
                        if g.size]
        self._ops = {"min": np.minimum, "prod": np.multiply,
                     "or": np.maximum if st.or_method == "max" else _probor}
        self._weighted = bool((st.weight != 1.0).any())
        self._firing = []
        for var, col in zip(st.inputs, st.antecedent.T):
            k = len(var.terms)
            neg = bool((col < 0).any())
            # rows of the extended array: mu, [1 - mu], ones (AND don't care), zeros (OR)
            ones = 2 * k if neg else k
            row = np.where(col > 0, col - 1, np.where(col < 0, -col - 1 + k, ones))
            rows = [np.where(col[g] == 0, ones if op != "or" else ones + 1, row[g])
                    for g, op in self._groups]
            self._firing.append((neg, ones, rows))
        self._grid = self._grid_order(st)
        self._reduce = []
        for cons in st.consequent.T:
            used = np.flatnonzero(cons > 0)
            terms = np.unique(cons[used]) - 1
            self._reduce.append((used, cons[used] - 1, terms,
                                 [[int(i) for i in used[cons[used] == k + 1]] for k in terms]))

    @staticmethod
    def _grid_order(st):
        """Each rule's index in the grid of input terms, or None if the rules are no grid.

        The index is ``slice(None)`` where the rules are in grid order (a view).

        A rule base is a *grid* when every rule ANDs one (non-negated) term of
        every input and the rules cover each combination once (the paper's 5 x 5
        table); its strengths are then the t-norm of the inputs' memberships
        broadcast against each other, one operation, with no gathers.
        """
        sizes = [len(v.terms) for v in st.inputs]
        if (st.is_or.any() or (st.antecedent <= 0).any() or st.and_method not in ("min", "prod")
                or st.n_rules != int(np.prod(sizes))):
            return None
        flat = np.ravel_multi_index(tuple((st.antecedent - 1).T), sizes)
        if not np.array_equal(np.sort(flat), np.arange(st.n_rules)):
            return None
        return slice(None) if np.array_equal(flat, np.arange(st.n_rules)) else flat

    def _fire_grid(self, flat):
        st = self.structure
        op = self._ops[st.and_method]
        strength = None
        for var, x in zip(st.inputs, flat):
            mu = var.fuzzify(x)
            strength = mu if strength is None else op(strength[:, None, :], mu[None, :, :]) \
                .reshape(-1, x.size)                   # row-major: the last input fastest
        strength = strength[self._grid]
        if self._weighted:
            strength = strength * st.weight[:, None]
        return strength

    def fire(self, flat):
        """Firing strengths, shape (n_rules, N), of flat NaN-free input arrays."""
        st = self.structure
        if self._grid is not None:
            return self._fire_grid(flat)
        n = flat[0].size
        single = len(self._groups) == 1
        strength = np.empty((st.n_rules, n)) if not single else None
        for i, (var, x, (neg, ones, rows)) in enumerate(zip(st.inputs, flat, self._firing)):
            k = len(var.terms)
            ext = np.empty((ones + 2, n))
            var.fuzzify(x, out=ext[:k])
            if neg:
                np.subtract(1.0, ext[:k], out=ext[k:ones])
            ext[ones] = 1.0
            ext[ones + 1] = 0.0
            for (sel, op), r in zip(self._groups, rows):
                vals = ext.take(r, axis=0)
                if single:
                    strength = vals if i == 0 else self._ops[op](strength, vals, out=strength)
                else:
                    strength[sel] = vals if i == 0 else self._ops[op](strength[sel], vals)
        if self._weighted:
            strength *= st.weight[:, None]
        return strength

    def term_levels(self, strength, o):
        """Term indices and levels of the implied pieces of output `o`."""
        st = self.structure
        used, cons, terms, per_term = self._reduce[o]
        if st.aggregation == "sum" and st.implication == "min":
            return cons, strength[used]
        red = np.maximum if st.aggregation == "max" else np.add
        levels = np.empty((len(terms), strength.shape[1]))
        # row by row into the output: no gathered copy of the strengths (a few
        # rules per term, so a reduce over a gather costs more than it saves)
        for j, idx in enumerate(per_term):
            out = levels[j]
            if len(idx) == 1:
                out[...] = strength[idx[0]]
                continue
            red(strength[idx[0]], strength[idx[1]], out=out)
            for i in idx[2:]:
                red(out, strength[i], out=out)
        return terms, levels

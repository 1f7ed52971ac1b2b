"""Fast exact centroid for max-min systems whose output terms overlap pairwise.

For max aggregation and min implication, on an elementary interval where at
most two output terms are non-zero (true of every Ruspini partition and of
most hand-made designs), ``max(P1, P2) = P1 + P2 - min(P1, P2)`` with
``P_k = min(a_k, line_k)`` and ``min(P1, P2) = min(min(a1, a2), line_1, line_2)``.
So the area and first moment of the aggregated set are sums, with signs, of
integrals of one *capped segment* ``int min(c, line)`` over a straight
piece.  With ``lo``/``hi`` the smaller/larger end value of the line, length
``h`` and ``t = clip(c, lo, hi) - lo``, ``D = hi - lo``::

    int min(c, line) dx     = h min(c, lo) + h (t - t^2 / (2 D))
    int z min(c, line) dz   = h z_m min(c, lo) + h^2 (t / 2 - t^3 / (6 D^2))

(``z`` measured from the ``lo`` end), a polynomial in the features
``min(c, lo), t, t^2, t^3``.  The whole centroid therefore is a ratio of two
dot products of a few feature rows with fixed coefficients: one matrix
product, exact to rounding, with no sort and no output grid.

:func:`compile_fast_paths` builds that for a :class:`MamdaniSystem`, plus a
pure-Python scalar path for scalar calls.  Systems that do not qualify
(Gaussian terms, product implication, sum aggregation, more than two terms
overlapping on an interval, OR/NOT rules, other defuzzifiers) use the general
exact path of :mod:`.defuzz`.  :func:`centroid_table` (the coefficients) is
shared with the array-API evaluator of :mod:`.arrayeval`.

Everything here is built from the system's declared interface:
:meth:`MamdaniSystem.structure`, :meth:`MamdaniSystem.fire`,
:meth:`MamdaniSystem.term_levels` and the public geometry of the terms
(:meth:`LinguisticVariable.interval_lines`, :attr:`Trapezoidal.vertical_edges`).
"""

import bisect

import numpy as np

from .membership import Trapezoidal

__all__ = ["compile_fast_paths", "centroid_table"]

# points per chunk of the batch path, which bounds its temporaries (the paper's
# system: 25 rule strengths, 13 MB at this size); larger chunks cost fewer calls,
# and small ones cost up to twice the time per point
_CHUNK = 65536


def _segment_features(p, q, u, w):
    """Feature key and (area, moment) coefficients of one capped segment."""
    h = q - p
    lo, hi = min(u, w), max(u, w)
    rising = w >= u
    x_lo = p if rising else q
    sig = 1.0 if rising else -1.0
    d = hi - lo
    k2 = 0.5 / d if d > 0 else 0.0
    k3 = 1.0 / (6.0 * d * d) if d > 0 else 0.0
    xm = 0.5 * (p + q)
    # features: [min(c, lo), t, t^2, t^3]
    area = (h, h, -h * k2, 0.0)
    moment = (h * xm, x_lo * h + sig * h * h / 2.0, -x_lo * h * k2, -sig * h * h * k3)
    return (lo, hi if d > 0 else lo), area, moment


def _output_segments(geometry):
    """Signed capped segments ``(level_key, p, q, u, w, sign)`` or None if not eligible."""
    segs = []
    n_terms, n_int = geometry.u.shape
    for i in range(n_int):
        p, q = geometry.p[i], geometry.q[i]
        active = [k for k in range(n_terms) if geometry.u[k, i] > 0 or geometry.w[k, i] > 0]
        if len(active) > 2:
            return None
        for k in active:
            segs.append(((k,), p, q, geometry.u[k, i], geometry.w[k, i], 1.0))
        if len(active) == 2:
            k1, k2 = active
            u1, w1, u2, w2 = (geometry.u[k1, i], geometry.w[k1, i],
                              geometry.u[k2, i], geometry.w[k2, i])
            den = (w1 - u1) - (w2 - u2)
            s = (u2 - u1) / den if den != 0 else -1.0
            cuts = [0.0] + ([s] if 0.0 < s < 1.0 else []) + [1.0]
            for s0, s1 in zip(cuts[:-1], cuts[1:]):
                lo_v = min(u1 + s0 * (w1 - u1), u2 + s0 * (w2 - u2))
                hi_v = min(u1 + s1 * (w1 - u1), u2 + s1 * (w2 - u2))
                segs.append(((k1, k2), p + s0 * (q - p), p + s1 * (q - p), lo_v, hi_v, -1.0))
    return segs


class _CentroidTable:
    """Feature groups and coefficients of the capped-segment centroid.

    Groups sharing a level (one term, or the min of two terms) and the same
    ``lo``/``hi`` share their features; single-term and two-term groups form
    two blocks evaluated with a few array operations each.
    """

    def __init__(self, segs, universe):
        groups = {}
        for key, p, q, u, w, sign in segs:
            (lo, hi), area, moment = _segment_features(p, q, u, w)
            g = groups.setdefault((key, lo, hi), [np.zeros(4), np.zeros(4)])
            g[0] += sign * np.array(area)
            g[1] += sign * np.array(moment)
        # A coefficient at rounding level of its polynomial's largest (a sum of
        # symmetric pieces that cancel exactly, ~1e-17) is a zero.
        self.groups = [(key, lo, hi, _clean(a), _clean(m))
                       for (key, lo, hi), (a, m) in groups.items()]
        # Two blocks (single-term and two-term levels); each writes its feature rows
        # [min(c, lo)] (only if some lo > 0), t, t^2 and the t^3 of the groups that
        # have a cubic term (a symmetric cap has none: only the terms cut by the
        # universe's ends do) into one buffer, and a single matrix product with the
        # stacked coefficients gives area and moment.
        self.blocks, cols, row = [], [], 0
        for size in (1, 2):
            sel = [g for g in self.groups if len(g[0]) == size]
            if not sel:
                continue
            keys = np.array([g[0] for g in sel])
            # contiguous term indices -> slices (views) instead of gathers
            take = []
            for col in keys.T:
                if (np.diff(col) == 1).all():
                    take.append(slice(int(col[0]), int(col[-1]) + 1))
                else:
                    take.append(col)
            lo = np.array([g[1] for g in sel])[:, None]
            hi = np.array([g[2] for g in sel])[:, None]
            coef = np.array([[g[3] for g in sel], [g[4] for g in sel]])   # (2, G, 4)
            use_c1 = bool((lo > 0).any())
            n = len(sel)
            cubic = np.flatnonzero((coef[:, :, 3] != 0).any(axis=0))
            if cubic.size == n:
                cubic = slice(0, n)
            elif cubic.size and (np.diff(cubic) == 1).all():
                cubic = slice(int(cubic[0]), int(cubic[-1]) + 1)
            n_cubic = len(range(n)[cubic]) if isinstance(cubic, slice) else cubic.size
            self.blocks.append((take, lo, hi, use_c1, bool(use_c1 or (hi < 1).any()),
                                row, n, cubic, n_cubic))
            cols.extend(coef[:, :, j] for j in ([0] if use_c1 else []) + [1, 2])
            cols.append(coef[:, cubic, 3])
            row += n * (3 if use_c1 else 2) + n_cubic
        self.coef = np.ascontiguousarray(np.concatenate(cols, axis=1))
        self.n_features = row
        self.midpoint = 0.5 * (universe[0] + universe[1])

    def batch(self, alpha):
        """Centroid for levels ``alpha`` of shape (n_terms, N)."""
        feat = np.empty((self.n_features, alpha.shape[1]))
        for take, lo, hi, use_c1, use_clip, r, n, cubic, n_cubic in self.blocks:
            if use_c1:
                c1 = feat[r:r + n]
                r += n
            t = feat[r:r + n]
            if len(take) == 1:
                c = alpha[take[0]]
            else:
                c = np.minimum(alpha[take[0]], alpha[take[1]], out=t)
            if use_c1:
                np.minimum(c, lo, out=c1)
            if use_clip and use_c1:
                np.clip(c, lo, hi, out=t)
                t -= lo
            elif use_clip:              # lo = 0 and levels are >= 0: only the cap
                np.minimum(c, hi, out=t)
            elif c is not t:
                t[...] = c
            square = np.multiply(t, t, out=feat[r + n:r + 2 * n])
            if n_cubic:         # (an index array gathers, into the buffer's rows)
                np.multiply(square[cubic], t[cubic], out=feat[r + 2 * n:r + 2 * n + n_cubic])
        area, moment = self.coef @ feat
        empty = ~(area > 0)
        return np.where(empty, self.midpoint, moment / np.where(empty, 1.0, area))


def _clean(coef):
    """Coefficients with those at rounding level of the largest set to zero."""
    tiny = 64 * np.finfo(float).eps * max(abs(float(v)) for v in coef)
    return tuple(0.0 if abs(v) <= tiny else float(v) for v in coef)


def centroid_table(structure):
    """Capped-segment centroid coefficients of a system, or why there are none.

    Parameters
    ----------
    structure : SystemStructure

    Returns
    -------
    table : _CentroidTable or None
        ``table.groups`` lists ``(terms, lo, hi, area_coef, moment_coef)``: the
        level is ``min(alpha[terms])``, the features ``[min(c, lo), t, t^2,
        t^3]`` with ``t = clip(c, lo, hi) - lo``.
    reason : str or None
        The unsupported feature when `table` is None.
    """
    st = structure
    checks = ((len(st.outputs) == 1, f"{len(st.outputs)} outputs (one is supported)"),
              (st.implication == "min", f"implication={st.implication!r} (needs 'min')"),
              (st.aggregation == "max", f"aggregation={st.aggregation!r} (needs 'max')"),
              (st.defuzzification == "centroid",
               f"defuzzification={st.defuzzification!r} (needs 'centroid')"),
              (st.geometry[0] is not None, "output terms that are not piecewise linear"))
    for ok, reason in checks:
        if not ok:
            return None, reason
    segs = _output_segments(st.geometry[0])
    if segs is None:
        return None, "more than two output terms overlapping on one interval"
    return _CentroidTable(segs, st.outputs[0].universe), None


def compile_fast_paths(system):
    """Fast batch and scalar evaluators for an eligible system.

    Parameters
    ----------
    system : MamdaniSystem

    Returns
    -------
    batch : callable or None
        ``batch(list_of_flat_input_arrays) -> list of (N,) arrays``.
    scalar : callable or None
        ``scalar(*floats) -> float`` (single-output systems only).
    """
    s, st = system, system.structure()
    if st.is_or.any() or (st.antecedent < 0).any() or (st.consequent <= 0).any():
        return None, None
    table, _ = centroid_table(st)
    if table is None:
        return None, None
    n_terms = len(st.outputs[0].terms)
    terms = st.consequent_terms[0]
    full = np.array_equal(terms, np.arange(n_terms))

    def chunk(flat):
        # the system's own firing and reduction, then the capped-segment centroid
        levels = s.term_levels(s.fire(flat), 0)[1]
        if not full:
            alpha = np.zeros((n_terms, levels.shape[1]))
            alpha[terms] = levels
            levels = alpha
        return table.batch(levels)

    def batch(flat):
        n = flat[0].size
        if n <= _CHUNK:
            return [chunk(flat)]
        out = np.empty(n)
        for j in range(0, n, _CHUNK):
            out[j:j + _CHUNK] = chunk([x[j:j + _CHUNK] for x in flat])
        return [out]

    return batch, _compile_scalar(s, table, batch)


def _group_poly(lo, hi, a, m):
    """Scalar evaluation record of one feature group."""
    # kind 0: lo == 0 and hi >= 1, so t = c (levels never exceed 1): a polynomial in c
    kind = 0 if (lo == 0 and hi >= 1) else 1
    # plain floats: Python arithmetic on them is faster than on numpy scalars
    return (kind,) + tuple(float(v) for v in (lo, hi, a[0], a[1], a[2], m[0], m[1], m[2], m[3]))


def _compile_scalar(s, table, batch):
    """Pure-Python evaluator for scalar inputs (AND rules, trapezoidal inputs).

    Per cell of the input grid (the product of the inputs' elementary
    intervals) the rules that can fire and the centroid groups they can
    touch are worked out once and cached, so a call only evaluates a few
    lines and polynomials.
    """
    st = s.structure()
    if not all(isinstance(mf, Trapezoidal) for v in st.inputs for mf in v.terms.values()):
        return None
    tables, jumps = [], []
    for v in st.inputs:
        knots, u, w = v.interval_lines()
        slope = (w - u) / np.diff(knots)
        intercept = u - slope * knots[:-1]
        lines = [[(k, float(slope[k, i]), float(intercept[k, i]))
                  for k in range(u.shape[0]) if u[k, i] > 0 or w[k, i] > 0]
                 for i in range(u.shape[1])]
        tables.append((v.universe[0], v.universe[1], [float(k) for k in knots[1:-1]], lines))
        lo, hi = v.universe
        jumps.append(frozenset(float(e) for mf in v.terms.values()
                               for e in mf.vertical_edges if lo < e < hi))
    rules = [(tuple(int(j) - 1 for j in row), float(wt), int(k) - 1)
             for row, wt, k in zip(st.antecedent, st.weight, st.consequent[:, 0])]
    by_level = {}
    for key, lo, hi, a, m in table.groups:
        by_level.setdefault(key, []).append(_group_poly(lo, hi, a, m))
    midpoint = float(table.midpoint)
    t_min = st.and_method == "min"
    names = s.input_names
    cache = {}

    def fallback(*xs):
        # exactly on an interior vertical edge: the value there is the edge's top (as in
        # MATLAB), which the per-interval lines do not give; use the array path
        return float(batch([np.array([x], dtype=float) for x in xs])[0][0])

    def plan(cell):
        act = [[k for k, _, _ in tab[3][c]] for tab, c in zip(tables, cell)]
        fired = []
        for pos, wt, k in rules:
            if all(j < 0 or j in a for j, a in zip(pos, act)):
                fired.append((tuple(-1 if j < 0 else a.index(j) for j, a in zip(pos, act)),
                              wt, k))
        terms = sorted({k for _, _, k in fired})
        slot = {k: n for n, k in enumerate(terms)}
        fired = [(pos, wt, slot[k]) for pos, wt, k in fired]
        groups = []
        for key, polys in by_level.items():
            if all(k in slot for k in key):
                idx = tuple(slot[k] for k in key)
                groups.extend((idx[0], idx[-1]) + g for g in polys)
        out = cache[cell] = ([tab[3][c] for tab, c in zip(tables, cell)], fired,
                             len(terms), groups)
        return out

    if len(tables) == 2 and t_min:
        return _scalar2(tables, plan, names, midpoint, jumps, fallback)

    def scalar(*xs):
        cell = []
        xc = []
        for i, x in enumerate(xs):
            lo, hi, inner, _ = tables[i]
            if not x >= lo:
                if x != x:
                    raise _nan_error(names[i])
                x = lo
            elif x > hi:
                x = hi
            xc.append(x)
            cell.append(bisect.bisect_right(inner, x))
        cell = tuple(cell)
        if any(x in jump for x, jump in zip(xc, jumps)):
            return fallback(*xc)
        lines, fired, n_slots, groups = cache.get(cell) or plan(cell)
        mus = []
        for x, act in zip(xc, lines):
            mu = []
            for _, sl, ic in act:
                v = sl * x + ic
                mu.append(0.0 if v < 0.0 else (1.0 if v > 1.0 else v))
            mus.append(mu)
        alpha = [0.0] * n_slots
        for pos, wt, k in fired:
            st = 1.0
            for j, mu in zip(pos, mus):
                if j >= 0:
                    v = mu[j]
                    if t_min:
                        if v < st:
                            st = v
                    else:
                        st *= v
            st *= wt
            if st > alpha[k]:
                alpha[k] = st
        area, moment = _group_sums(alpha, groups, 0.0, 0.0)
        return moment / area if area > 0.0 else midpoint

    return scalar


def _nan_error(name):
    return ValueError(f"input {name!r} contains NaN "
                      "(pass nan='propagate' to get NaN outputs instead)")


def _group_sums(alpha, groups, area, moment):
    """Add the capped-segment groups' area and moment at levels `alpha` (scalar path)."""
    for k1, k2, kind, lo, hi, a0, a1, a2, m0, m1, m2, m3 in groups:
        c = alpha[k1]
        if alpha[k2] < c:
            c = alpha[k2]
        if c <= 0.0:
            continue
        if kind == 0:
            area += c * (a1 + c * a2)
            moment += c * (m1 + c * (m2 + c * m3))
        else:
            c1 = c if c < lo else lo
            t = ((c if c < hi else hi) - lo) if c > lo else 0.0
            area += a0 * c1 + t * (a1 + t * a2)
            moment += m0 * c1 + t * (m1 + t * (m2 + t * m3))
    return area, moment


def _scalar2(tables, plan, names, midpoint, jumps, fallback):
    """Two-input, min t-norm specialisation of the scalar path (all cells planned)."""
    (lo0, hi0, inner0, lines0), (lo1, hi1, inner1, lines1) = tables
    plans = []
    for c0 in range(len(lines0)):
        row = []
        for c1 in range(len(lines1)):
            act, fired, n_slots, groups = plan((c0, c1))
            # a "don't care" clause (index -1) is the constant line 0 x + 1
            line = [[(0.0, 1.0) if i < 0 else ln[i][1:] for i in range(-1, len(ln))]
                    for ln in act]
            rules = tuple(line[0][i + 1] + line[1][j + 1] + (wt, k) for (i, j), wt, k in fired)
            simple = tuple((k1, a1, a2, m1, m2, m3)
                           for k1, k2, kind, lo, hi, a0, a1, a2, m0, m1, m2, m3 in groups
                           if k1 == k2 and kind == 0)
            other = tuple(g for g in groups if not (g[0] == g[1] and g[2] == 0))
            row.append((rules, n_slots, simple, other))
        plans.append(row)
    bisect_right = bisect.bisect_right
    jump0, jump1 = jumps

    def scalar2(x0, x1):
        if not x0 >= lo0:
            if x0 != x0:
                raise _nan_error(names[0])
            x0 = lo0
        elif x0 > hi0:
            x0 = hi0
        if not x1 >= lo1:
            if x1 != x1:
                raise _nan_error(names[1])
            x1 = lo1
        elif x1 > hi1:
            x1 = hi1
        if (jump0 and x0 in jump0) or (jump1 and x1 in jump1):
            return fallback(x0, x1)
        rules, n_slots, simple, other = plans[bisect_right(inner0, x0)][bisect_right(inner1, x1)]
        alpha = [0.0] * n_slots
        for s0, i0, s1, i1, wt, k in rules:
            a = s0 * x0 + i0
            b = s1 * x1 + i1
            if b < a:
                a = b
            a *= wt
            if a > alpha[k]:
                alpha[k] = a
        area = moment = 0.0
        for k, a1, a2, m1, m2, m3 in simple:
            c = alpha[k]
            area += c * (a1 + c * a2)
            moment += c * (m1 + c * (m2 + c * m3))
        if other:
            area, moment = _group_sums(alpha, other, area, moment)
        return moment / area if area > 0.0 else midpoint

    return scalar2

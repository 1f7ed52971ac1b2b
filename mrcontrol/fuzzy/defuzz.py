"""Aggregation of clipped/scaled output terms and defuzzification.

Exactness
---------
When every output term is piecewise linear (triangles, trapezoids) the
aggregated output set is piecewise linear too, for both implications (min
clips a term: ``min(a, mu(x))``; product scales it: ``a * mu(x)``) and both
aggregations (max, sum).  Its kinks can only lie at

* the breakpoints of the terms (the *elementary intervals* between them are
  where every term is one straight line),
* the points where a line reaches its cut level ``a``,
* the crossings of two clipped or scaled terms.

:func:`aggregate_exact` computes all of these candidate points on every
elementary interval (vectorised over the batch, no output grid), so that the
aggregated set is exactly linear between consecutive points, and
:func:`defuzzify` then integrates it in closed form: ``int f`` and
``int x f`` of a linear piece are exact, the bisector solves a quadratic on
one piece, and the maxima of a piecewise-linear function lie at its points.
The remaining error is floating-point rounding (about 1e-15).

Gaussian terms are not piecewise linear; :func:`aggregate_grid` samples
them on a uniform grid of ``resolution`` points (plus every piecewise-linear
breakpoint) and the same integration then is the trapezoid rule, with an
error of order ``(width / resolution)**2`` times the curvature of the set.

MATLAB's sampled evaluation
---------------------------
:func:`aggregate_sampled` and :func:`defuzz_sampled` reproduce MATLAB's
``evalfis``: the aggregated set on ``NumSamplePoints`` evenly spaced points
of the output universe (no breakpoints added) and the discrete centroid
``sum(mu y) / sum(mu)``; ``'mom'``, ``'som'`` and ``'lom'`` take the samples
where ``mu`` is largest.

Empty output set
----------------
If no rule fires the aggregated set is identically zero; every method then
returns the midpoint of the output universe (MATLAB's convention) rather than
a NaN.
"""

import numpy as np

from ..blocks.checks import choice, real, real_array

__all__ = ["DEFUZZ_METHODS", "SAMPLED_METHODS", "defuzzify", "aggregate_exact",
           "aggregate_grid", "aggregate_sampled", "defuzz_sampled"]

#: Accepted defuzzification method names.
DEFUZZ_METHODS = ("centroid", "bisector", "mom", "som", "lom")
#: Methods offered on MATLAB-style samples (:func:`defuzz_sampled`).
SAMPLED_METHODS = ("centroid", "mom", "som", "lom")


class OutputGeometry:
    """Elementary intervals of an output variable and each term's line on them.

    Parameters
    ----------
    variable : LinguisticVariable
        Output variable with piecewise-linear terms.

    Attributes
    ----------
    p, q : ndarray, shape (n_intervals,)
        Interval ends (inside the universe).
    u, w : ndarray, shape (n_terms, n_intervals)
        Value of each term's line at ``p`` (right limit) and at ``q`` (left limit).
    """

    def __init__(self, variable):
        knots, self.u, self.w = variable.interval_lines()
        self.p, self.q = knots[:-1], knots[1:]


def _safe_div(num, den):
    out = np.zeros(np.broadcast_shapes(np.shape(num), np.shape(den)))
    np.divide(num, den, out=out, where=den != 0)
    return out


def aggregate_exact(geometry, terms, levels, implication="min", aggregation="max"):
    """Exact points of the aggregated piecewise-linear output set.

    Parameters
    ----------
    geometry : OutputGeometry
        Output variable geometry.
    terms : array_like of int, shape (n_pieces,)
        0-based term index of each piece.
    levels : ndarray, shape (n_pieces, N)
        Cut level (min implication) or scale (product implication) of each piece.
    implication : {'min', 'prod'}
    aggregation : {'max', 'sum'}

    Returns
    -------
    x, f : ndarray, shape (n_points, N)
        Sorted abscissae and the aggregated membership there; the set is
        exactly linear between consecutive points.
    """
    terms = np.asarray(terms, dtype=int)
    levels = np.asarray(levels, dtype=float)
    n_batch = levels.shape[1]
    # append a dummy zero piece used to pad the per-interval piece lists
    u = np.vstack([geometry.u[terms], np.zeros((1, geometry.p.size))])
    w = np.vstack([geometry.w[terms], np.zeros((1, geometry.p.size))])
    lev = np.vstack([levels, np.zeros((1, n_batch))])
    active = (u[:-1] > 0) | (w[:-1] > 0)                     # (P, I)
    m = max(1, int(active.sum(axis=0).max()))
    idx = np.full((geometry.p.size, m), len(terms))
    for i in range(geometry.p.size):
        act = np.flatnonzero(active[:, i])
        idx[i, :act.size] = act
    cols = np.arange(geometry.p.size)[:, None]
    ui, di = u[idx, cols], w[idx, cols] - u[idx, cols]        # (I, M)
    a = lev[idx]                                              # (I, M, N)
    ui3, di3 = ui[..., None], di[..., None]
    cand = [np.zeros((geometry.p.size, 1, n_batch)), np.ones((geometry.p.size, 1, n_batch))]
    if implication == "min":
        if aggregation == "max":
            # line j meets level l (includes j == l: the cut point of piece j)
            num = a[:, None, :, :] - ui3[:, :, None, :]
            cand.append(_safe_div(num, di3[:, :, None, :]).reshape(-1, m * m, n_batch))
            # line j meets line l: fixed points of the interval
            ll = _safe_div(ui[:, None, :] - ui[:, :, None], di[:, :, None] - di[:, None, :])
            cand.append(np.broadcast_to(ll.reshape(-1, m * m, 1), (ll.shape[0], m * m, n_batch)))
        else:
            cand.append(_safe_div(a - ui3, di3))
    elif aggregation == "max":
        au, ad = a * ui3, a * di3
        num = au[:, None, :, :] - au[:, :, None, :]
        cand.append(_safe_div(num, ad[:, :, None, :] - ad[:, None, :, :])
                    .reshape(-1, m * m, n_batch))
    s = np.sort(np.clip(np.concatenate(cand, axis=1), 0.0, 1.0), axis=1)   # (I, C, N)
    line = ui[:, :, None, None] + s[:, None, :, :] * di[:, :, None, None]  # (I, M, C, N)
    piece = (np.minimum(a[:, :, None, :], line) if implication == "min"
             else a[:, :, None, :] * line)
    f = piece.max(axis=1) if aggregation == "max" else piece.sum(axis=1)
    h = (geometry.q - geometry.p)[:, None, None]
    x = geometry.p[:, None, None] + s * h
    return x.reshape(-1, n_batch), f.reshape(-1, n_batch)


def aggregate_grid(variable, terms, levels, implication="min", aggregation="max",
                   resolution=2001):
    """Aggregated output set sampled on a fine grid (for non piecewise-linear terms).

    Parameters
    ----------
    variable : LinguisticVariable
        Output variable.
    terms, levels, implication, aggregation
        As in :func:`aggregate_exact`.
    resolution : int, optional
        Number of uniform grid points over the universe (default 2001); the
        piecewise-linear breakpoints are added to the grid.

    Returns
    -------
    x : ndarray, shape (n_points, 1)
    f : ndarray, shape (n_points, N)
    """
    lo, hi = variable.universe
    x = np.union1d(np.linspace(lo, hi, int(resolution)), variable.knots())
    return _aggregate_at(x, variable, terms, levels, implication, aggregation)


def aggregate_sampled(variable, terms, levels, implication, aggregation, n_points):
    """Aggregated output set at MATLAB's ``n_points`` evenly spaced samples.

    Parameters
    ----------
    variable : LinguisticVariable
        Output variable.
    terms, levels, implication, aggregation
        As in :func:`aggregate_exact`.
    n_points : int
        ``NumSamplePoints`` (>= 2): ``linspace(lo, hi, n_points)``, nothing added.

    Returns
    -------
    x : ndarray, shape (n_points, 1)
    f : ndarray, shape (n_points, N)
    """
    x = np.linspace(*variable.universe, int(n_points))
    return _aggregate_at(x, variable, terms, levels, implication, aggregation)


def _aggregate_at(x, variable, terms, levels, implication, aggregation):
    """Aggregated set at the points `x` (1-D): ``(x[:, None], f)``."""
    mfs = list(variable.terms.values())
    mu = np.array([mfs[k](x) for k in np.asarray(terms, dtype=int)])   # (P, S)
    levels = np.asarray(levels, dtype=float)
    f = np.empty((x.size, levels.shape[1]))
    step = max(1, 2_000_000 // max(1, mu.size))
    for j in range(0, levels.shape[1], step):
        lev = levels[:, None, j:j + step]
        piece = np.minimum(lev, mu[:, :, None]) if implication == "min" else lev * mu[:, :, None]
        f[:, j:j + step] = piece.max(axis=0) if aggregation == "max" else piece.sum(axis=0)
    return x[:, None], f


def defuzzify(x, mu, method="centroid", universe=None):
    """Defuzzify piecewise-linear fuzzy sets given by their points.

    The set is the linear interpolation through ``(x, mu)``; for such sets
    every method is exact.

    Parameters
    ----------
    x : array_like, shape (S,) or (S, N)
        Sorted abscissae (repeated abscissae are allowed, e.g. at a jump).
    mu : array_like, shape (S,) or (S, N)
        Membership at `x`, >= 0.
    method : {'centroid', 'bisector', 'mom', 'som', 'lom'}
        Centroid of area; bisector of area; mean, smallest or largest of
        maximum.  ``'mom'`` is the centre of the set where the maximum is
        reached (length-weighted over plateaus; the mean of the points if the
        maximum is only reached at isolated points).
    universe : tuple of float, optional
        ``(lo, hi)``; its midpoint is returned for an empty set (default: the
        ends of `x`).

    Returns
    -------
    ndarray, shape (N,) or float
        Crisp value(s).

    Raises
    ------
    ValueError
        For an unknown method or mismatched shapes.

    Examples
    --------
    >>> float(defuzzify([0.0, 1.0, 3.0], [0.0, 1.0, 0.0]))
    1.3333333333333333
    >>> float(defuzzify([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 1.0, 0.0], "som"))
    1.0
    """
    choice(method, "defuzzification method", DEFUZZ_METHODS)
    x = real_array(x, "x")
    mu = real_array(mu, "mu", low=0.0)
    if x.ndim not in (1, 2) or mu.ndim not in (1, 2):
        raise ValueError(f"x and mu must be 1-D or 2-D arrays, got shapes {x.shape} and "
                         f"{mu.shape}")
    if universe is not None:
        if isinstance(universe, (str, bytes, dict)) or not hasattr(universe, "__len__") or \
                len(universe) != 2:
            raise TypeError(f"universe must be a pair (lo, hi) or None, got {universe!r}")
        universe = tuple(real(u, "universe") for u in universe)
    scalar = mu.ndim == 1
    if scalar:
        mu = mu[:, None]
    if x.ndim == 1:
        x = x[:, None]
    if x.shape[0] != mu.shape[0] or x.shape[0] < 2:
        raise ValueError(f"x and mu need the same number (>= 2) of points, "
                         f"got {x.shape} and {mu.shape}")
    if universe is None:
        universe = (float(x.min()), float(x.max()))
    out = _defuzz_points(x, mu, method, 0.5 * (universe[0] + universe[1]))
    return float(out[0]) if scalar else out


def defuzz_sampled(x, f, method, midpoint):
    """Discrete defuzzification of a sampled set, as MATLAB's ``defuzz``.

    Parameters
    ----------
    x : ndarray, shape (S, 1) or (S, N)
        Sample points.
    f : ndarray, shape (S, N)
        Aggregated membership at `x`.
    method : {'centroid', 'mom', 'som', 'lom'}
        ``sum(f x) / sum(f)``; mean, smallest or largest `x` where ``f`` equals
        its maximum.
    midpoint : float
        Returned where the set is empty (``sum(f) == 0``).

    Returns
    -------
    ndarray, shape (N,)
    """
    choice(method, "method (on samples)", SAMPLED_METHODS)
    x = np.broadcast_to(x, f.shape)
    total = f.sum(axis=0)
    empty = ~(total > 0)
    if method == "centroid":
        out = (f * x).sum(axis=0) / np.where(empty, 1.0, total)
    else:
        at_max = f == f.max(axis=0)
        if method == "mom":
            out = (x * at_max).sum(axis=0) / np.maximum(at_max.sum(axis=0), 1)
        elif method == "som":
            out = np.where(at_max, x, np.inf).min(axis=0)
        else:
            out = np.where(at_max, x, -np.inf).max(axis=0)
    return np.where(empty, midpoint, out)


def _defuzz_points(x, f, method, midpoint):
    """Core of :func:`defuzzify`: x (S, N or 1), f (S, N) -> (N,)."""
    x = np.broadcast_to(x, f.shape)
    dx = np.diff(x, axis=0)
    f0, f1, x0, x1 = f[:-1], f[1:], x[:-1], x[1:]
    seg = 0.5 * dx * (f0 + f1)
    area = seg.sum(axis=0)
    empty = ~(area > 0)
    if method == "centroid":
        moment = (dx / 6.0 * (f0 * (2.0 * x0 + x1) + f1 * (x0 + 2.0 * x1))).sum(axis=0)
        out = moment / np.where(empty, 1.0, area)
    elif method == "bisector":
        cum = np.cumsum(seg, axis=0)
        half = 0.5 * area
        j = np.argmax(cum >= half, axis=0)[None, :]
        take = lambda a: np.take_along_axis(a, j, axis=0)[0]  # noqa: E731
        rem = half - (take(cum) - take(seg))
        fa, fb, xa, d = take(f0), take(f1), take(x0), take(dx)
        k = _safe_div(fb - fa, d)
        # area from xa to xa+t under fa + k t equals rem; stable root of k t^2/2 + fa t = rem
        root = fa + np.sqrt(np.maximum(fa * fa + 2.0 * k * rem, 0.0))
        out = np.minimum(xa + _safe_div(2.0 * rem, root), xa + d)
    else:
        fmax = f.max(axis=0)
        empty = ~(fmax > 0)
        at_max = f >= fmax * (1.0 - 1e-12)
        if method == "som":
            out = np.where(at_max, x, np.inf).min(axis=0)
        elif method == "lom":
            out = np.where(at_max, x, -np.inf).max(axis=0)
        else:
            plateau = at_max[:-1] & at_max[1:] & (dx > 0)
            length = (dx * plateau).sum(axis=0)
            centre = (dx * plateau * (x0 + x1)).sum(axis=0) / 2.0
            first = np.concatenate([np.ones((1, f.shape[1]), bool), dx > 0], axis=0)
            pts = at_max & first
            mean_pts = (x * pts).sum(axis=0) / np.maximum(pts.sum(axis=0), 1)
            out = np.where(length > 0, centre / np.where(length > 0, length, 1.0), mean_pts)
    return np.where(empty, midpoint, out)

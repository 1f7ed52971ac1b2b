"""Linguistic variables: a bounded universe and named membership functions (terms)."""


import numpy as np

from ..blocks.checks import mapping, real, sequence
from .membership import MembershipFunction, Trapezoidal, Triangular, _trapezoid_values

__all__ = ["LinguisticVariable", "evenly_spaced_triangles"]

#: Largest magnitude of a universe end (the exact integrals square the abscissae).
UNIVERSE_LIMIT = 1e100


def _universe(universe):
    """``(lo, hi)`` of a universe: finite, within :data:`UNIVERSE_LIMIT`, ``lo < hi``."""
    if isinstance(universe, (str, bytes, dict)):
        raise TypeError(f"universe must be a pair (lo, hi), got {universe!r}")
    try:
        lo, hi = universe
    except (TypeError, ValueError):
        raise TypeError(f"universe must be a pair (lo, hi), got {universe!r}") from None
    lo, hi = (real(u, f"universe {end}", low=-UNIVERSE_LIMIT, high=UNIVERSE_LIMIT)
              for u, end in ((lo, "lo"), (hi, "hi")))
    if not lo < hi:
        raise ValueError(f"universe must have lo < hi, got {universe!r}")
    return lo, hi


class LinguisticVariable:
    """A linguistic variable on a bounded universe.

    Parameters
    ----------
    name : str
        Variable name (a valid identifier is recommended; used in rules).
    universe : tuple of float
        ``(lo, hi)``, finite, ``lo < hi``, both within ``[-1e100, 1e100]``
        (the exact integrals square the abscissae; beyond that they would
        overflow).  Inputs are clamped into it; output terms are integrated
        over it.
    terms : dict of str to MembershipFunction
        Term (label) names and their membership functions, in display order.

    Raises
    ------
    ValueError
        If the universe is not finite, increasing and within 1e100, or a term
        name repeats.
    TypeError
        If a term is not a :class:`MembershipFunction`.

    Examples
    --------
    >>> from mrcontrol.fuzzy import Triangular
    >>> v = LinguisticVariable("e", (-1, 1), {"N": Triangular(-2, -1, 1),
    ...                                      "P": Triangular(-1, 1, 2)})
    >>> v.fuzzify(0.5).tolist()
    [0.25, 0.75]
    """

    def __init__(self, name, universe, terms):
        if not isinstance(name, str) or not name:
            raise TypeError(f"name must be a non-empty string, got {name!r}")
        lo, hi = _universe(universe)
        terms = mapping(terms, "terms")
        if not terms:
            raise ValueError(f"terms: variable {name!r} needs at least one term")
        for label, mf in terms.items():
            if not isinstance(label, str) or not label:
                raise TypeError(f"terms: term names must be non-empty strings, got {label!r}")
            if not isinstance(mf, MembershipFunction):
                raise TypeError(f"terms: term {label!r} of {name!r} is not a "
                                f"MembershipFunction: {mf!r}")
        self.name = name
        self.universe = (lo, hi)
        self.terms = terms
        # all-trapezoid variables are fuzzified with one stacked evaluation
        self._stacked = None
        if all(isinstance(mf, Trapezoidal) for mf in terms.values()):
            cols = np.array([mf.slopes for mf in terms.values()])
            self._stacked = tuple(c[:, None] for c in cols.T)

    @property
    def labels(self):
        """Term names, in order (list of str)."""
        return list(self.terms)

    @property
    def piecewise_linear(self):
        """True if every term is piecewise linear."""
        return all(mf.piecewise_linear for mf in self.terms.values())

    def index(self, label):
        """Position of term `label` (raises ValueError naming the accepted labels)."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise ValueError(
                f"unknown term {label!r} for variable {self.name!r}; "
                f"accepted: {self.labels}") from None

    def clamp(self, x):
        """Clamp `x` (array-like) into the universe."""
        lo, hi = self.universe
        return np.clip(np.asarray(x, dtype=float), lo, hi)

    def fuzzify(self, x, out=None):
        """Membership of `x` in every term.

        Parameters
        ----------
        x : array_like
            Values (any shape).  Values outside the universe are clamped to it.
        out : ndarray, optional
            Array of shape ``(n_terms,) + x.shape`` to write into.

        Returns
        -------
        ndarray
            Shape ``(n_terms,) + x.shape``.
        """
        x = self.clamp(x)
        if self._stacked is not None:
            shape = (-1,) + (1,) * x.ndim
            params = [p.reshape(shape) for p in self._stacked]
            return _trapezoid_values(x, *params, out=out)
        mu = np.stack([mf(x) for mf in self.terms.values()])
        if out is None:
            return mu
        out[...] = mu
        return out

    def interval_lines(self):
        """Each term's straight line on each elementary interval of the universe.

        The elementary intervals lie between consecutive :meth:`knots`; on each,
        every piecewise-linear term is one straight line (right next to a
        vertical edge too).

        Returns
        -------
        knots : ndarray, shape (n_intervals + 1,)
        u, w : ndarray, shape (n_terms, n_intervals)
            Each term's value at the left end (right limit) and at the right
            end (left limit) of each interval.

        Raises
        ------
        ValueError
            If a term is not piecewise linear.
        """
        if not self.piecewise_linear:
            raise ValueError(f"variable {self.name!r} has non piecewise-linear terms")
        knots = self.knots()
        p, h = knots[:-1], np.diff(knots)
        # the line through two interior points, extrapolated to the interval ends
        f1 = self.fuzzify(p + h / 3.0)
        f2 = self.fuzzify(p + 2.0 * h / 3.0)
        u, w = 2.0 * f1 - f2, 2.0 * f2 - f1
        # snap the rounding of the extrapolation (a few 1e-16) onto 0 and 1
        for v in (u, w):
            v[np.abs(v) < 1e-12] = 0.0
            v[np.abs(v - 1.0) < 1e-12] = 1.0
        return knots, np.maximum(u, 0.0), np.maximum(w, 0.0)

    def knots(self):
        """Sorted unique breakpoints of all piecewise-linear terms inside the universe,
        including the universe ends (ndarray)."""
        lo, hi = self.universe
        pts = [lo, hi]
        for mf in self.terms.values():
            if mf.piecewise_linear:
                pts.extend(x for x in mf.knots[0] if lo < x < hi)
        return np.unique(np.array(pts, dtype=float))

    def __repr__(self):
        return (f"LinguisticVariable({self.name!r}, universe={self.universe}, "
                f"terms={self.terms!r})")


def evenly_spaced_triangles(name, universe, labels):
    """Linguistic variable with evenly spaced, overlapping triangles.

    The `n` peaks are spread evenly from ``lo`` to ``hi``; each triangle reaches
    zero at its neighbours' peaks, so the memberships sum to one everywhere on
    the universe (a Ruspini partition).  The two outer triangles have their
    peaks on the universe ends and their outer feet one spacing beyond them, so
    inside the universe they look like shoulders with a slope.

    Parameters
    ----------
    name : str
        Variable name.
    universe : tuple of float
        ``(lo, hi)``.
    labels : sequence of str
        Term names, from the lowest to the highest (at least 2).

    Returns
    -------
    LinguisticVariable

    Examples
    --------
    >>> v = evenly_spaced_triangles("x", (-1, 1), ["N", "Z", "P"])
    >>> v.terms["Z"]
    Triangular(-1, 0, 1)
    """
    labels = sequence(labels, "labels")
    if len(labels) < 2:
        raise ValueError(f"labels needs at least 2 names, got {labels!r}")
    if not all(isinstance(label, str) and label for label in labels):
        raise TypeError(f"labels must be non-empty strings, got {labels!r}")
    lo, hi = _universe(universe)
    n = len(labels)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    # symmetric formula: peaks i and n-1-i are exact mirror images about mid
    peaks = [mid + half * (2 * i - (n - 1)) / (n - 1) for i in range(n)]
    peaks[0], peaks[-1] = lo, hi
    h = (hi - lo) / (n - 1)
    ext = [lo - h] + peaks + [hi + h]
    terms = {lab: Triangular(ext[i], ext[i + 1], ext[i + 2]) for i, lab in enumerate(labels)}
    return LinguisticVariable(name, (lo, hi), terms)

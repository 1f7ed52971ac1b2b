"""Membership functions: triangular, trapezoidal (incl. shoulders) and Gaussian.

Every membership function is a small immutable object with a vectorised
``__call__`` (arrays of any shape in, same shape out) and an array-API form
:meth:`~MembershipFunction.array_values` (any array namespace, e.g. JAX).  The
piecewise-linear ones (:class:`Triangular`, :class:`Trapezoidal`) also expose
their breakpoints (:attr:`MembershipFunction.knots`, :attr:`Trapezoidal.abcd`),
which the exact defuzzifiers use.
"""

import math

import numpy as np

from ..blocks.checks import real

__all__ = ["MembershipFunction", "Triangular", "Trapezoidal", "Gaussian", "Gaussian2"]


def _trapezoid_values(x, a, ila, d, ird, out=None):
    """Trapezoid memberships ``clip(min((x - a) ila, (d - x) ird), 0, 1)``.

    Shared by :class:`Trapezoidal` (scalar parameters) and
    :meth:`LinguisticVariable.fuzzify` (parameters stacked as ``(n_terms, 1)``
    columns, all terms at once).  ``ila = 1 / (b - a)`` and ``ird = 1 / (d - c)``
    are ``inf`` at a vertical edge: there ``0 * inf`` is NaN, which ``fmin``
    skips, so the value at the edge is the other side's (1 on a plateau).  A
    product that overflows (a steep side far away) is ``+-inf``, clipped like
    any value beyond 0 or 1.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        rise, fall = np.subtract(x, a), np.subtract(d, x)
        if not isinstance(rise, np.ndarray):            # 0-d input: numpy scalars
            return np.clip(np.fmin(rise * ila, fall * ird), 0.0, 1.0)
        # in place: two temporaries in all, on batches of thousands of points
        np.multiply(rise, ila, out=rise)
        np.multiply(fall, ird, out=fall)
        mu = np.fmin(rise, fall, out=rise if out is None else out)
    return np.clip(mu, 0.0, 1.0, out=mu)


def _inverse_width(lo, hi):
    return 1.0 / (hi - lo) if hi > lo else math.inf


class MembershipFunction:
    """Base class of the membership functions.

    Subclasses implement :meth:`__call__` and set :attr:`params` and
    :attr:`fis_type` (the MATLAB name, e.g. ``'trimf'``).

    Attributes
    ----------
    params : tuple of float
        Parameters in MATLAB ``.fis`` order.
    fis_type : str
        MATLAB Fuzzy Logic Toolbox name of the shape.
    piecewise_linear : bool
        True if the function is piecewise linear (exact defuzzification applies).
    """

    fis_type = ""
    piecewise_linear = False

    def __call__(self, x):  # pragma: no cover - abstract
        raise NotImplementedError

    def array_values(self, x, xp):
        """Membership of `x` computed with the array namespace `xp` only.

        Used by :meth:`MamdaniSystem.evaluate_array` (numpy, JAX, ...): array-API
        operations, no in-place writes, no branching on values, differentiable
        where the function is.

        Parameters
        ----------
        x : array
            Real floating array of namespace `xp` (any shape).
        xp : module
            Array namespace (``array_api_compat.array_namespace(x)``).

        Returns
        -------
        array
            Same shape and dtype as `x`.

        Raises
        ------
        TypeError
            For a membership function without an array-API form (a subclass
            that does not implement this method).
        """
        raise TypeError(f"{type(self).__name__} has no array-API form (implement "
                        "array_values(x, xp) to use it with evaluate_array)")

    @property
    def knots(self):
        """Breakpoints ``(xs, ys)`` of a piecewise-linear function (None otherwise)."""
        return None

    @property
    def support(self):
        """Interval ``(lo, hi)`` outside which the membership is zero (may be infinite)."""
        raise NotImplementedError  # pragma: no cover

    def __repr__(self):
        args = ", ".join(f"{p:g}" for p in self.params)
        return f"{type(self).__name__}({args})"

    def __eq__(self, other):
        return type(self) is type(other) and self.params == other.params

    def __hash__(self):
        return hash((type(self).__name__, self.params))


class Trapezoidal(MembershipFunction):
    """Trapezoidal membership function (MATLAB ``trapmf``).

    Zero left of `a`, rises linearly to 1 at `b`, equals 1 on ``[b, c]``, falls
    to 0 at `d`.  ``a == b`` (or ``c == d``) gives a vertical edge, which is how
    left (right) shoulders are written: e.g. ``Trapezoidal(lo, lo, c, d)``.
    At a vertical edge the value at the edge itself is 1 (as in MATLAB).

    Parameters
    ----------
    a, b, c, d : float
        Breakpoints, ``a <= b <= c <= d``.

    Raises
    ------
    ValueError
        If the breakpoints are not finite and ordered.

    Examples
    --------
    >>> mf = Trapezoidal(0.0, 1.0, 2.0, 4.0)
    >>> float(mf(3.0))
    0.5
    """

    fis_type = "trapmf"
    piecewise_linear = True

    def __init__(self, a, b, c, d):
        a, b, c, d = (real(v, n) for n, v in zip("abcd", (a, b, c, d)))
        if not a <= b <= c <= d:
            raise ValueError(f"breakpoints must satisfy a <= b <= c <= d, got {(a, b, c, d)}")
        if a == d:
            raise ValueError("a trapezoid needs a < d (zero width)")
        self.params = (a, b, c, d)
        self._abcd = (a, b, c, d)
        #: ``(a, 1 / (b - a), d, 1 / (d - c))`` as used by :func:`_trapezoid_values`
        self.slopes = (a, _inverse_width(a, b), d, _inverse_width(c, d))

    def __call__(self, x):
        return _trapezoid_values(np.asarray(x, dtype=float), *self.slopes)

    def array_values(self, x, xp):
        # a vertical edge is a step (value 1 at the edge itself), not 0 * inf
        a, b, c, d = self._abcd
        _, ila, _, ird = self.slopes
        left = xp.astype(x >= a, x.dtype) if a == b else (x - a) * ila
        right = xp.astype(x <= d, x.dtype) if c == d else (d - x) * ird
        return xp.clip(xp.minimum(left, right), 0.0, 1.0)

    @property
    def abcd(self):
        """Breakpoints ``(a, b, c, d)`` of the trapezoid (``b == c`` for a triangle)."""
        return self._abcd

    @property
    def vertical_edges(self):
        """Positions of the vertical edges (``a`` if ``a == b``, ``d`` if ``c == d``)."""
        a, b, c, d = self._abcd
        return ((a,) if a == b else ()) + ((d,) if c == d else ())

    @property
    def knots(self):
        a, b, c, d = self.params
        return (a, b, c, d), (0.0, 1.0, 1.0, 0.0)

    @property
    def support(self):
        return self.params[0], self.params[3]


class Triangular(Trapezoidal):
    """Triangular membership function (MATLAB ``trimf``).

    Parameters
    ----------
    a, b, c : float
        Left foot, peak and right foot, ``a <= b <= c``, ``a < c``.

    Raises
    ------
    ValueError
        If the breakpoints are not finite and ordered.

    Examples
    --------
    >>> mf = Triangular(-1.0, 0.0, 1.0)
    >>> mf([-0.5, 0.0, 2.0]).tolist()
    [0.5, 1.0, 0.0]
    """

    fis_type = "trimf"

    def __init__(self, a, b, c):
        a, b, c = (real(v, n) for n, v in zip("abc", (a, b, c)))
        if not (a <= b <= c and a < c):
            raise ValueError(f"breakpoints must satisfy a <= b <= c and a < c, got {(a, b, c)}")
        super().__init__(a, b, b, c)
        self.params = (self._abcd[0], self._abcd[1], self._abcd[3])

    @property
    def knots(self):
        a, b, c = self.params
        return (a, b, c), (0.0, 1.0, 0.0)

    @property
    def support(self):
        return self.params[0], self.params[2]


class Gaussian(MembershipFunction):
    """Gaussian membership function (MATLAB ``gaussmf``), ``exp(-(x-mean)^2 / (2 sigma^2))``.

    Parameters
    ----------
    sigma : float
        Standard deviation, > 0.
    mean : float
        Centre.

    Notes
    -----
    The argument order ``(sigma, mean)`` is MATLAB's.  Gaussian terms are not
    piecewise linear: systems using them are defuzzified on a fine grid (see
    :func:`mrcontrol.fuzzy.defuzzify`).

    Examples
    --------
    >>> float(Gaussian(1.0, 0.0)(0.0))
    1.0
    """

    fis_type = "gaussmf"

    def __init__(self, sigma, mean):
        sigma = real(sigma, "sigma", low=0.0, low_open=True)
        mean = real(mean, "mean")
        self.params = (sigma, mean)

    def __call__(self, x):
        with np.errstate(over="ignore"):            # far in the tail: exp(-inf) = 0
            return self.array_values(np.asarray(x, dtype=float), np)

    def array_values(self, x, xp):
        sigma, mean = self.params
        z = (x - mean) / sigma
        return xp.exp(-0.5 * z * z)

    @property
    def support(self):
        return -math.inf, math.inf


class Gaussian2(MembershipFunction):
    """Two-sided Gaussian membership function (MATLAB ``gauss2mf``).

    ``y1 * y2`` with ``y1 = exp(-(x - c1)^2 / (2 sigma1^2))`` left of `c1` (1
    right of it) and ``y2 = exp(-(x - c2)^2 / (2 sigma2^2))`` right of `c2` (1
    left of it): a plateau of 1 on ``[c1, c2]`` when ``c1 <= c2``, MATLAB's
    definition for ``c1 > c2`` too.

    Parameters
    ----------
    sigma1, c1, sigma2, c2 : float
        MATLAB's order; ``sigma1, sigma2 > 0``.

    Raises
    ------
    ValueError
        If a parameter is not finite or a sigma is not > 0.

    Examples
    --------
    >>> mf = Gaussian2(1.0, 0.0, 2.0, 1.0)
    >>> mf([0.0, 0.5, 1.0]).tolist()
    [1.0, 1.0, 1.0]
    """

    fis_type = "gauss2mf"

    def __init__(self, sigma1, c1, sigma2, c2):
        self.params = (real(sigma1, "sigma1", low=0.0, low_open=True), real(c1, "c1"),
                       real(sigma2, "sigma2", low=0.0, low_open=True), real(c2, "c2"))

    def __call__(self, x):
        with np.errstate(over="ignore"):            # far in the tails: exp(-inf) = 0
            return self.array_values(np.asarray(x, dtype=float), np)

    def array_values(self, x, xp):
        s1, c1, s2, c2 = self.params
        z1, z2 = (x - c1) / s1, (x - c2) / s2
        one = xp.ones_like(x)
        y1 = xp.where(x <= c1, xp.exp(-0.5 * z1 * z1), one)
        y2 = xp.where(x >= c2, xp.exp(-0.5 * z2 * z2), one)
        return y1 * y2

    @property
    def support(self):
        return -math.inf, math.inf

"""Fixed-step explicit Runge-Kutta schemes, one Butcher tableau each.

A scheme is data, not code: a :class:`ButcherTableau` gives the stage nodes
``c``, the stage coefficients ``a`` and the weights ``b`` of an explicit
Runge-Kutta method, and the numpy and JAX engines both step with whatever
tableau they are given (:func:`mrcontrol.engine.core.rk_step`,
:func:`mrcontrol.engine.backends.jax_function`). The engines sample the
external inputs at the tableau's distinct nodes (:attr:`ButcherTableau.nodes`).

:data:`SOLVERS` holds the schemes by name, :func:`get_solver` looks one up:

``"rk4"``
    Classical Runge-Kutta, order 4, four stages (the default,
    ``mrcontrol.config.defaults["engine.solver"]``).
``"bosh3"``
    Bogacki-Shampine, order 3, three stages (its third-order solution,
    without the embedded error estimate).
``"heun"``
    Heun's method (explicit trapezoidal rule), order 2, two stages.

Examples
--------
>>> from mrcontrol.engine.solvers import get_solver
>>> get_solver("heun").order, get_solver("heun").nodes
(2, (0.0, 1.0))
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from fractions import Fraction

from .. import config

__all__ = ["ButcherTableau", "RK4", "BOSH3", "HEUN", "SOLVERS", "get_solver"]


def _coefficient(value, name):
    """An exact Fraction for integers and fractions, a float otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must hold real numbers, got {value!r}")
    try:
        as_float = float(value)
    except OverflowError:
        as_float = math.inf
    if not math.isfinite(as_float):
        raise ValueError(f"{name} must hold finite numbers, got {value!r}")
    return Fraction(value) if isinstance(value, numbers.Rational) else as_float


def _sequence(value, name):
    """``value`` as a tuple, or a TypeError naming it."""
    if not isinstance(value, (str, bytes, dict, set, frozenset)):
        try:
            return tuple(value)
        except TypeError:
            pass
    raise TypeError(f"{name} must be a sequence, got {value!r}")


@dataclass(frozen=True)
class ButcherTableau:
    """An explicit Runge-Kutta scheme of ``s`` stages.

    Stage ``i`` evaluates the right-hand side at ``t0 + c[i] h`` and
    ``x + h * sum_j a[i][j] k_j``; the step returns ``x + h * sum_i b[i] k_i``.
    Integer and :class:`fractions.Fraction` coefficients are kept exact:
    the engines then form each combination over a common denominator
    (``(h / 6) * (k1 + 2 k2 + 2 k3 + k4)`` for RK4).

    Parameters
    ----------
    name : str
        Name of the scheme (the key it is registered by in :data:`SOLVERS`).
    order : int
        Order of convergence, >= 1.
    a : sequence of sequences of real
        Row ``i`` (``i = 0 ... s - 1``) holds the ``i`` coefficients
        ``a[i][0] ... a[i][i - 1]``; row 0 is empty (explicit scheme).
    b : sequence of real
        ``s`` weights summing to 1.
    c : sequence of real
        ``s`` nodes in ``[0, 1]``, ``c[0] = 0``, each the sum of its row of ``a``.

    Raises
    ------
    ValueError, TypeError
        If the coefficients do not describe a consistent explicit scheme.
    """

    name: str
    order: int
    a: tuple
    b: tuple
    c: tuple

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"name must be a non-empty str, got {self.name!r}")
        if isinstance(self.order, bool) or not isinstance(self.order, numbers.Integral) or \
                self.order < 1:
            raise ValueError(f"order must be an integer >= 1, got {self.order!r}")
        rows = _sequence(self.a, "a")
        b = tuple(_coefficient(v, "b") for v in _sequence(self.b, "b"))
        c = tuple(_coefficient(v, "c") for v in _sequence(self.c, "c"))
        s = len(b)
        if s < 1 or len(c) != s or len(rows) != s:
            raise ValueError(f"a, b and c must describe the same number (>= 1) of stages, got "
                             f"{len(rows)} rows of a, {len(b)} weights and {len(c)} nodes")
        a = []
        for i, row in enumerate(rows):
            row = _sequence(row, f"a[{i}]")
            if len(row) != i:
                raise ValueError(f"a[{i}] must hold {i} coefficient(s) (an explicit scheme), "
                                 f"got {row!r}")
            a.append(tuple(_coefficient(v, f"a[{i}]") for v in row))
        if c[0] != 0 or any(not 0 <= v <= 1 for v in c):
            raise ValueError(f"c must start at 0 and lie in [0, 1], got {self.c!r}")
        for i, row in enumerate(a):        # (float sums: huge values give inf, not errors)
            total = sum(float(v) for v in row)
            if not abs(total - float(c[i])) <= 1e-12:
                raise ValueError(f"a[{i}] must sum to c[{i}] = {float(c[i])!r}, got {total!r}")
        total = sum(float(v) for v in b)
        if not abs(total - 1.0) <= 1e-12:
            raise ValueError(f"b must sum to 1, got {total!r}")
        object.__setattr__(self, "a", tuple(a))
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)

    @property
    def stages(self):
        """Number of stages ``s`` (right-hand-side evaluations per step)."""
        return len(self.b)

    @property
    def nodes(self):
        """The step fractions where the inputs are sampled: the distinct ``c`` and 1.

        Sorted, as floats. The end of the step (1) is always a node: a sampled
        block renews its held outputs there, on the inputs at the step's end.
        """
        return tuple(sorted({float(v) for v in self.c} | {1.0}))

    @property
    def node_index(self):
        """For each stage, the index of its node ``c[i]`` in :attr:`nodes`."""
        nodes = self.nodes
        return tuple(nodes.index(float(v)) for v in self.c)

    @property
    def bidiagonal(self):
        """Whether each stage uses only the previous stage's slope (``a[i][j] = 0``, j < i - 1)."""
        return all(v == 0 for row in self.a for v in row[:-1])


def _tableau(name, order, a, b, c):
    f = Fraction
    return ButcherTableau(name, order, tuple(tuple(f(v) for v in row) for row in a),
                          tuple(f(v) for v in b), tuple(f(v) for v in c))


#: Classical Runge-Kutta (order 4).
RK4 = _tableau("rk4", 4, ((), ("1/2",), (0, "1/2"), (0, 0, 1)),
               ("1/6", "1/3", "1/3", "1/6"), (0, "1/2", "1/2", 1))

#: Bogacki-Shampine (order 3), its third-order solution.
BOSH3 = _tableau("bosh3", 3, ((), ("1/2",), (0, "3/4")), ("2/9", "1/3", "4/9"),
                 (0, "1/2", "3/4"))

#: Heun's method, the explicit trapezoidal rule (order 2).
HEUN = _tableau("heun", 2, ((), (1,)), ("1/2", "1/2"), (0, 1))

#: The schemes by name.
SOLVERS = {t.name: t for t in (RK4, BOSH3, HEUN)}


def get_solver(solver=None, argument="solver"):
    """The tableau of a scheme: by name, as given, or the default for ``None``.

    Parameters
    ----------
    solver : str, ButcherTableau or None
        A name of :data:`SOLVERS`, a tableau of your own, or ``None`` for
        ``mrcontrol.config.defaults["engine.solver"]``.
    argument : str, optional
        The argument name errors give.

    Returns
    -------
    ButcherTableau

    Raises
    ------
    ValueError
        If the name is not one of :data:`SOLVERS` (the message lists them).
    TypeError
        If ``solver`` is neither a name, a tableau nor ``None``.
    """
    if solver is None:
        solver = config.defaults["engine.solver"]
    if isinstance(solver, ButcherTableau):
        return solver
    if not isinstance(solver, str):
        raise TypeError(f"{argument} must be a solver name ({', '.join(map(repr, SOLVERS))}) "
                        f"or a ButcherTableau, got {type(solver).__name__}")
    if solver not in SOLVERS:
        raise ValueError(f"{argument} must be one of {', '.join(map(repr, SOLVERS))} (or a "
                         f"ButcherTableau), got {solver!r}")
    return SOLVERS[solver]

"""Fixed-step schemes, one tableau each: explicit Runge-Kutta and Rosenbrock.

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
``"ros3"``
    A linearly implicit (Rosenbrock) scheme, :class:`RosenbrockTableau`:
    order 3, three stages, L-stable (Sandu et al. 1997). The default for a
    system with a stiff block (:data:`STIFF_SOLVER`).

A Rosenbrock step solves ``(I / (gamma h) - J) k_i = f(x + sum_j a_ij k_j) +
sum_j (c_ij / h) k_j + h gammas_i df/dt`` with the Jacobian ``J`` of the whole
system at the step's start (the JAX engine differentiates the loop, the numpy engine takes
finite differences), and returns ``x + sum_i m_i k_i``
(:func:`mrcontrol.engine.core.rosenbrock_step`).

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

__all__ = ["ButcherTableau", "RosenbrockTableau", "RK4", "BOSH3", "HEUN", "ROS3",
           "SOLVERS", "STIFF_SOLVER", "get_solver"]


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


def _check_name_order(name, order):
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty str, got {name!r}")
    if isinstance(order, bool) or not isinstance(order, numbers.Integral) or order < 1:
        raise ValueError(f"order must be an integer >= 1, got {order!r}")


class _Nodes:
    """The inputs' sample points of a scheme whose stage times are ``_times()``."""

    @property
    def nodes(self):
        """The step fractions where the inputs are sampled: the distinct stage times and 1.

        Sorted, as floats. The end of the step (1) is always a node: a sampled
        block renews its held outputs there, on the inputs at the step's end.
        """
        return tuple(sorted({float(v) for v in self._times()} | {1.0}))

    @property
    def node_index(self):
        """For each stage, the index of its time in :attr:`nodes`."""
        nodes = self.nodes
        return tuple(nodes.index(float(v)) for v in self._times())


@dataclass(frozen=True)
class ButcherTableau(_Nodes):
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
        _check_name_order(self.name, self.order)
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

    def _times(self):
        return self.c

    #: Explicit scheme: no Jacobian, no linear solve.
    implicit = False

    @property
    def bidiagonal(self):
        """Whether each stage uses only the previous stage's slope (``a[i][j] = 0``, j < i - 1)."""
        return all(v == 0 for row in self.a for v in row[:-1])


@dataclass(frozen=True)
class RosenbrockTableau(_Nodes):
    """A linearly implicit (Rosenbrock) scheme of ``s`` stages, one Jacobian per step.

    In the form of Hairer and Wanner (IV.7, eq. 7.25) with ``W = I / (gamma h) - J``,
    ``J`` the Jacobian of the right-hand side at the step's start::

        W k_i = f(t0 + alpha[i] h, x + sum_j a[i][j] k_j) + sum_j (c[i][j] / h) k_j
                + h gammas[i] df/dt
        x_new = x + sum_i m[i] k_i

    ``df/dt`` is the rate of the right-hand side through time and the
    inputs at the step's start, the inputs' rate taken from their samples at
    the scheme's nodes (the derivative of their interpolating polynomial; the
    grid cuts every step at the inputs' jumps).

    Parameters
    ----------
    name : str
        Name of the scheme (its key in :data:`SOLVERS`).
    order : int
        Order of convergence (with the exact Jacobian), >= 1.
    gamma : float
        Diagonal coefficient, > 0.
    a, c : sequence of sequences of real
        Row ``i`` holds ``i`` coefficients (row 0 is empty).
    m : sequence of real
        ``s`` weights.
    gammas : sequence of real
        ``s`` row sums of the scheme's ``Gamma`` matrix (``gammas[0] = gamma``),
        the weights of ``df/dt``.
    alpha : sequence of real
        The ``s`` stage times as fractions of the step, in ``[0, 1]``,
        ``alpha[0] = 0``.

    Raises
    ------
    ValueError, TypeError
        If the coefficients do not describe ``s`` consistent stages.
    """

    name: str
    order: int
    gamma: float
    a: tuple
    c: tuple
    m: tuple
    gammas: tuple
    alpha: tuple

    #: Linearly implicit: the engines form and solve ``W`` once per step.
    implicit = True

    def __post_init__(self):
        _check_name_order(self.name, self.order)
        gamma = float(_coefficient(self.gamma, "gamma"))
        if not gamma > 0:
            raise ValueError(f"gamma must be > 0, got {self.gamma!r}")
        m = tuple(float(_coefficient(v, "m")) for v in _sequence(self.m, "m"))
        nodes = tuple(float(_coefficient(v, "alpha")) for v in _sequence(self.alpha, "alpha"))
        gammas = tuple(float(_coefficient(v, "gammas"))
                       for v in _sequence(self.gammas, "gammas"))
        s = len(m)
        if len(gammas) != s or (s and abs(gammas[0] - gamma) > 1e-12):
            raise ValueError(f"gammas must hold {s} value(s), the first equal to gamma "
                             f"({gamma!r}), got {self.gammas!r}")
        rows = {}
        for label in ("a", "c"):
            value = _sequence(getattr(self, label), label)
            if len(value) != s:
                raise ValueError(f"{label} must hold {s} rows (one per weight of m), got "
                                 f"{len(value)}")
            rows[label] = []
            for i, row in enumerate(value):
                row = _sequence(row, f"{label}[{i}]")
                if len(row) != i:
                    raise ValueError(f"{label}[{i}] must hold {i} coefficient(s), got {row!r}")
                rows[label].append(tuple(float(_coefficient(v, f"{label}[{i}]")) for v in row))
        if s < 1 or len(nodes) != s or nodes[0] != 0 or any(not 0 <= v <= 1 for v in nodes):
            raise ValueError(f"alpha must hold {max(s, 1)} value(s) in [0, 1] starting at 0, "
                             f"got {self.alpha!r}")
        checked = {"gamma": gamma, "a": tuple(rows["a"]), "c": tuple(rows["c"]), "m": m,
                   "gammas": gammas, "alpha": nodes}
        for label, value in checked.items():       # (a frozen dataclass)
            object.__setattr__(self, label, value)

    @property
    def stages(self):
        """Number of stages ``s`` (right-hand-side evaluations besides the Jacobian)."""
        return len(self.m)

    def _times(self):
        return self.alpha

    @property
    def rate_weights(self):
        """Weights ``w`` of the inputs' rate at the step's start: ``sum_k w[k] u(nodes[k]) / h``.

        The derivative at 0 of the polynomial through the inputs at
        :attr:`nodes` (exact for inputs of that degree in time).
        """
        nodes = self.nodes
        weights = []
        for k, node in enumerate(nodes):
            others = [v for j, v in enumerate(nodes) if j != k]
            scale = math.prod(node - v for v in others)
            # d/ds prod_j (s - v_j) at s = 0: sum over the factor differentiated
            weights.append(sum(math.prod(-v for v in others if v is not skip)
                               for skip in others) / scale)
        return tuple(weights)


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

_G3 = 0.43586652150845899941601945119356

#: Rosenbrock ROS3 (Sandu, Verwer, Blom et al. 1997), order 3, L-stable.
ROS3 = RosenbrockTableau(
    "ros3", 3, _G3, ((), (1.0,), (1.0, 0.0)),
    ((), (-1.0156171083877702091975600115545,),
     (4.0759956452537699824805835358067, 9.2076794298330791242156818474003)),
    (1.0, 6.1697947043828245592553615689730, -0.42772256543218573326238373806514),
    (_G3, 0.24291996454816804366592249683314, 2.1851380027664058511513169485832),
    (0.0, _G3, _G3))

#: The schemes by name.
SOLVERS = {t.name: t for t in (RK4, BOSH3, HEUN, ROS3)}

#: The scheme of a system with a stiff block (one that declares stiff states,
#: :func:`mrcontrol.engine.graph.stiff_states`) when no ``solver`` is given.
STIFF_SOLVER = "ros3"


def get_solver(solver=None, argument="solver", stiff=False):
    """The tableau of a scheme: by name, as given, or the default for ``None``.

    Parameters
    ----------
    solver : str, ButcherTableau, RosenbrockTableau or None
        A name of :data:`SOLVERS`, a tableau of your own, or ``None`` for
        ``mrcontrol.config.defaults["engine.solver"]`` (:data:`STIFF_SOLVER`
        where ``stiff``).
    argument : str, optional
        The argument name errors give.
    stiff : bool, optional
        Whether the system has a stiff block (it picks the default).

    Returns
    -------
    ButcherTableau or RosenbrockTableau

    Raises
    ------
    ValueError
        If the name is not one of :data:`SOLVERS` (the message lists them).
    TypeError
        If ``solver`` is neither a name, a tableau nor ``None``.
    """
    if solver is None:
        solver = STIFF_SOLVER if stiff else config.defaults["engine.solver"]
    if isinstance(solver, (ButcherTableau, RosenbrockTableau)):
        return solver
    if not isinstance(solver, str):
        raise TypeError(f"{argument} must be a solver name ({', '.join(map(repr, SOLVERS))}), "
                        f"a ButcherTableau or a RosenbrockTableau, got {type(solver).__name__}")
    if solver not in SOLVERS:
        raise ValueError(f"{argument} must be one of {', '.join(map(repr, SOLVERS))} (or a "
                         f"tableau), got {solver!r}")
    return SOLVERS[solver]

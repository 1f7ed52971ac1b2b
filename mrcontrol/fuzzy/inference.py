"""Mamdani inference: fuzzify, fire the rules, aggregate, defuzzify (vectorised)."""

import numpy as np

from .compiled import compile_fast_paths
from .defuzz import DEFUZZ_METHODS, OutputGeometry, _defuzz_points, aggregate_exact, aggregate_grid
from .rules import RuleBase
from .variables import LinguisticVariable

__all__ = ["MamdaniSystem"]

_TNORMS = ("min", "prod")
_SNORMS = ("max", "probor")
_IMPLICATIONS = ("min", "prod")
_AGGREGATIONS = ("max", "sum")
_SCALAR_TYPES = frozenset({float, int, np.float64})


def _choice(name, value, accepted):
    if value not in accepted:
        raise ValueError(f"{name} must be one of {accepted}, got {value!r}")
    return value


def _probor(p, q, out=None):
    """Probabilistic OR ``p + q - p q``."""
    return np.subtract(p + q, p * q, out=out)


class MamdaniSystem:
    """A Mamdani fuzzy inference system.

    Parameters
    ----------
    inputs, outputs : sequence of LinguisticVariable
        Input and output variables (names must be unique).
    rules : RuleBase or sequence of Rule
        The rule base.
    and_method : {'min', 'prod'}, optional
        t-norm for AND clauses (default ``'min'``).
    or_method : {'max', 'probor'}, optional
        s-norm for OR clauses (default ``'max'``).
    implication : {'min', 'prod'}, optional
        Clip (min) or scale (prod) the consequent terms (default ``'min'``).
    aggregation : {'max', 'sum'}, optional
        Combine the implied sets (default ``'max'``).  ``'sum'`` is not clipped at 1.
    defuzzification : {'centroid', 'bisector', 'mom', 'som', 'lom'}, optional
        Default ``'centroid'``.
    resolution : int, optional
        Grid size used only when an output has Gaussian terms (default 2001);
        piecewise-linear outputs are defuzzified exactly without a grid.
    name : str, optional
        System name.

    Notes
    -----
    *Clamping.* Inputs outside their universe are clamped to its nearest end
    before fuzzification, so the output just beyond the edge equals the output
    at the edge.

    *NaN.* By default a NaN input raises ``ValueError``; with
    ``evaluate(..., nan='propagate')`` NaN inputs give NaN outputs at the same
    positions and the other points are computed normally.

    *Empty set.* If no rule fires, the output is the midpoint of the output
    universe.

    Examples
    --------
    >>> from mrcontrol.fuzzy import Rule, evenly_spaced_triangles
    >>> e = evenly_spaced_triangles("e", (-1, 1), ["N", "Z", "P"])
    >>> u = evenly_spaced_triangles("u", (-1, 1), ["N", "Z", "P"])
    >>> fis = MamdaniSystem([e], [u], [Rule({"e": "N"}, {"u": "P"}),
    ...                                Rule({"e": "Z"}, {"u": "Z"}),
    ...                                Rule({"e": "P"}, {"u": "N"})])
    >>> fis.evaluate(0.0)
    0.0
    >>> fis.evaluate([-1.0, 1.0]).round(4).tolist()
    [0.6667, -0.6667]
    """

    def __init__(self, inputs, outputs, rules, and_method="min", or_method="max",
                 implication="min", aggregation="max", defuzzification="centroid",
                 resolution=2001, name="fis"):
        self.inputs = list(inputs)
        self.outputs = list(outputs)
        for v in self.inputs + self.outputs:
            if not isinstance(v, LinguisticVariable):
                raise TypeError(f"inputs and outputs must be LinguisticVariable, got {v!r}")
        names = [v.name for v in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise ValueError(f"variable names must be unique, got {names}")
        if not self.inputs or not self.outputs:
            raise ValueError("a system needs at least one input and one output")
        self.rules = rules if isinstance(rules, RuleBase) else RuleBase(rules)
        self.and_method = _choice("and_method", and_method, _TNORMS)
        self.or_method = _choice("or_method", or_method, _SNORMS)
        self.implication = _choice("implication", implication, _IMPLICATIONS)
        self.aggregation = _choice("aggregation", aggregation, _AGGREGATIONS)
        self.defuzzification = _choice("defuzzification", defuzzification, DEFUZZ_METHODS)
        if int(resolution) < 11:
            raise ValueError(f"resolution must be an integer >= 11, got {resolution!r}")
        self.resolution = int(resolution)
        self.name = str(name)
        self._ante, self._cons, self._weight, self._is_or = self.rules.compile(
            self.inputs, self.outputs)
        self._geometry = [OutputGeometry(v) if v.piecewise_linear else None
                          for v in self.outputs]
        self._n_inputs = len(self.inputs)
        self._weighted = bool((self._weight != 1.0).any())
        self._compile_firing()
        self._fast = compile_fast_paths(self)

    # ------------------------------------------------------------------ inputs
    @property
    def input_names(self):
        """Names of the inputs, in order."""
        return [v.name for v in self.inputs]

    @property
    def output_names(self):
        """Names of the outputs, in order."""
        return [v.name for v in self.outputs]

    def _collect(self, args, kwargs, nan):
        if nan not in ("raise", "propagate"):
            raise ValueError(f"nan must be 'raise' or 'propagate', got {nan!r}")
        if args and kwargs:
            raise TypeError("give the inputs either positionally or by name, not both")
        if kwargs:
            missing = [n for n in self.input_names if n not in kwargs]
            extra = [n for n in kwargs if n not in self.input_names]
            if missing or extra:
                raise ValueError(f"inputs must be exactly {self.input_names}; "
                                 f"missing {missing}, unknown {extra}")
            args = [kwargs[n] for n in self.input_names]
        if len(args) != len(self.inputs):
            raise TypeError(f"expected {len(self.inputs)} inputs {self.input_names}, "
                            f"got {len(args)}")
        try:
            arrays = [np.asarray(a, dtype=float) for a in args]
        except (TypeError, ValueError) as exc:
            raise TypeError(f"inputs must be real numbers or arrays: {exc}") from None
        try:
            arrays = np.broadcast_arrays(*arrays)
        except ValueError:
            raise ValueError(f"input shapes {[a.shape for a in arrays]} do not broadcast "
                             f"(inputs {self.input_names})") from None
        bad = np.zeros(arrays[0].shape, bool)
        for name, a in zip(self.input_names, arrays):
            nan_mask = np.isnan(a)
            if nan == "raise" and nan_mask.any():
                raise ValueError(f"input {name!r} contains NaN "
                                 "(pass nan='propagate' to get NaN outputs instead)")
            bad |= nan_mask
        return arrays, bad

    # -------------------------------------------------------------- inference
    def firing_strengths(self, *args, **kwargs):
        """Firing strength of every rule (weights included).

        Parameters
        ----------
        *args, **kwargs
            Input values, positionally in :attr:`input_names` order or by name.

        Returns
        -------
        ndarray, shape (n_rules,) + input shape
        """
        arrays, _ = self._collect(args, kwargs, "raise")
        shape = arrays[0].shape
        flat = [a.reshape(-1) for a in arrays]
        return self._fire(flat).reshape((len(self.rules),) + shape)

    def _compile_firing(self):
        """Row indices for :meth:`_fire` and reduction lists for :meth:`_pieces`."""
        and_idx, or_idx = np.flatnonzero(~self._is_or), np.flatnonzero(self._is_or)
        self._groups = [(g, op) for g, op in ((and_idx, self.and_method), (or_idx, "or"))
                        if g.size]
        self._firing = []
        for var, col in zip(self.inputs, self._ante.T):
            k = len(var.terms)
            neg = bool((col < 0).any())
            # rows of the extended array: mu, [1 - mu], ones (AND don't care), zeros (OR)
            ones = 2 * k if neg else k
            row = np.where(col > 0, col - 1, np.where(col < 0, -col - 1 + k, ones))
            rows = [np.where(col[g] == 0, ones if op != "or" else ones + 1, row[g])
                    for g, op in self._groups]
            self._firing.append((neg, ones, rows))
        self._reduce = []
        for cons in self._cons.T:
            used = np.flatnonzero(cons > 0)
            terms = np.unique(cons[used]) - 1
            self._reduce.append((used, cons[used] - 1, terms,
                                 [used[cons[used] == k + 1] for k in terms]))

    def _fire(self, flat):
        """Firing strengths, shape (n_rules, N), of flat input arrays."""
        n = flat[0].size
        ops = {"min": np.minimum, "prod": np.multiply,
               "or": np.maximum if self.or_method == "max" else _probor}
        single = len(self._groups) == 1
        strength = np.empty((len(self.rules), n)) if not single else None
        for i, (var, x, (neg, ones, rows)) in enumerate(zip(self.inputs, flat, self._firing)):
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
                    strength = vals if i == 0 else ops[op](strength, vals, out=strength)
                else:
                    strength[sel] = vals if i == 0 else ops[op](strength[sel], vals)
        if self._weighted:
            strength *= self._weight[:, None]
        return strength

    def _pieces(self, strength, o):
        """Term indices and levels of the implied sets of output `o`."""
        used, cons, terms, per_term = self._reduce[o]
        if self.aggregation == "sum" and self.implication == "min":
            return cons, strength[used]
        red = np.maximum if self.aggregation == "max" else np.add
        levels = np.empty((len(terms), strength.shape[1]))
        for j, idx in enumerate(per_term):
            red.reduce(strength.take(idx, axis=0), axis=0, out=levels[j])
        return terms, levels

    def aggregated_set(self, *args, output=None, **kwargs):
        """Points of the aggregated output set (exact for piecewise-linear terms).

        Parameters
        ----------
        *args, **kwargs
            Input values (any broadcastable shapes; flattened to N points).
        output : str, optional
            Output name (default: the first).

        Returns
        -------
        x, mu : ndarray, shape (n_points, N)
            The set is linear between consecutive points.
        """
        o = 0 if output is None else self.output_names.index(output)
        arrays, _ = self._collect(args, kwargs, "raise")
        strength = self._fire([a.reshape(-1) for a in arrays])
        return self._aggregate(strength, o)

    def _aggregate(self, strength, o):
        terms, levels = self._pieces(strength, o)
        if self._geometry[o] is not None:
            return aggregate_exact(self._geometry[o], terms, levels,
                                   self.implication, self.aggregation)
        return aggregate_grid(self.outputs[o], terms, levels, self.implication,
                              self.aggregation, self.resolution)

    def evaluate(self, *args, nan="raise", method=None, **kwargs):
        """Crisp output(s) for the given inputs.

        Parameters
        ----------
        *args, **kwargs
            Input values, positionally in :attr:`input_names` order or by
            name; array_like of any broadcastable shapes.  Values outside the
            universe are clamped to it.
        nan : {'raise', 'propagate'}, optional
            What to do with NaN inputs (default ``'raise'``).
        method : str, optional
            Override the defuzzification method for this call.

        Returns
        -------
        ndarray or float or dict
            For a single-output system, an array with the broadcast input
            shape (a float for scalar inputs); for several outputs a dict
            ``{name: array}``.

        Raises
        ------
        ValueError
            For NaN inputs (unless ``nan='propagate'``), unknown input names
            or an unknown method.
        """
        fast = self._fast[1]
        if (fast is not None and method is None and nan == "raise" and not kwargs
                and len(args) == self._n_inputs):
            for a in args:
                if type(a) not in _SCALAR_TYPES:
                    break
            else:
                return fast(*args)
        method = self.defuzzification if method is None else _choice(
            "method", method, DEFUZZ_METHODS)
        arrays, bad = self._collect(args, kwargs, nan)
        shape = arrays[0].shape
        flat = [np.where(bad, 0.5 * sum(v.universe), a).reshape(-1)
                for a, v in zip(arrays, self.inputs)]
        results = {}
        batch = self._batch_path(method)
        if flat[0].size == 0:
            values = [np.empty(0) for _ in self.outputs]
        elif batch is not None:
            values = batch(flat)
        else:
            strength = self._fire(flat)
            values = []
            for o, var in enumerate(self.outputs):
                x, f = self._aggregate(strength, o)
                values.append(_defuzz_points(x, f, method, 0.5 * sum(var.universe)))
        for var, val in zip(self.outputs, values):
            val = np.where(bad.reshape(-1), np.nan, val).reshape(shape)
            results[var.name] = float(val) if val.ndim == 0 else val
        return results[self.outputs[0].name] if len(self.outputs) == 1 else results

    __call__ = evaluate

    def scalar_function(self):
        """The compiled pure-Python evaluator for scalar inputs, or None.

        Available for single-output systems with trapezoidal/triangular
        inputs, AND rules, min implication, max aggregation and centroid
        (see :mod:`mrcontrol.fuzzy.compiled`).  It takes the inputs as
        floats, positionally, clamps them, raises ``ValueError`` on NaN and
        returns a float; it skips :meth:`evaluate`'s argument handling, which
        makes it the cheapest call in a simulation loop.

        Returns
        -------
        callable or None
        """
        return self._fast[1]

    def _batch_path(self, method):
        return self._fast[0] if method == self.defuzzification else None

    def __repr__(self):
        return (f"MamdaniSystem(name={self.name!r}, inputs={self.input_names}, "
                f"outputs={self.output_names}, rules={len(self.rules)}, "
                f"and={self.and_method!r}, implication={self.implication!r}, "
                f"aggregation={self.aggregation!r}, defuzz={self.defuzzification!r})")


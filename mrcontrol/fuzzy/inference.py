"""Mamdani inference: fuzzify, fire the rules, aggregate, defuzzify (vectorised)."""

import numpy as np

from ..blocks.checks import choice, integer, sequence
from .arrayeval import ArrayEvaluator
from .compiled import compile_fast_paths
from .defuzz import (
    DEFUZZ_METHODS,
    SAMPLED_METHODS,
    OutputGeometry,
    _defuzz_points,
    aggregate_exact,
    aggregate_grid,
    aggregate_sampled,
    defuzz_sampled,
)
from .firing import RuleFiring
from .rules import RuleBase
from .structure import SystemStructure
from .variables import LinguisticVariable

__all__ = ["MamdaniSystem"]

_TNORMS = ("min", "prod")
_SNORMS = ("max", "probor")
_IMPLICATIONS = ("min", "prod")
_AGGREGATIONS = ("max", "sum")
_SCALAR_TYPES = frozenset({float, int, np.float64})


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
    num_sample_points : int, optional
        MATLAB's ``NumSamplePoints`` (default 101, MATLAB's default), kept for
        ``.fis`` files.  It does not change :meth:`evaluate`, which is exact;
        ``evaluate(..., sample_points=fis.num_sample_points)`` reproduces
        MATLAB's ``evalfis``.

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

    *Declared interface.* :meth:`structure` (a read-only
    :class:`~mrcontrol.fuzzy.SystemStructure`), :meth:`fire` and
    :meth:`term_levels` are what the compiled paths build on.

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
                 resolution=2001, name="fis", num_sample_points=101):
        self.inputs = sequence(inputs, "inputs")
        self.outputs = sequence(outputs, "outputs")
        for v in self.inputs + self.outputs:
            if not isinstance(v, LinguisticVariable):
                raise TypeError(f"inputs and outputs must be LinguisticVariable, got {v!r}")
        names = [v.name for v in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise ValueError(f"inputs and outputs: variable names must be unique, got {names}")
        if not self.inputs or not self.outputs:
            raise ValueError("inputs and outputs: a system needs at least one input and one "
                             "output")
        self.rules = rules if isinstance(rules, RuleBase) else RuleBase(rules)
        self.and_method = choice(and_method, "and_method", _TNORMS)
        self.or_method = choice(or_method, "or_method", _SNORMS)
        self.implication = choice(implication, "implication", _IMPLICATIONS)
        self.aggregation = choice(aggregation, "aggregation", _AGGREGATIONS)
        self.defuzzification = choice(defuzzification, "defuzzification", DEFUZZ_METHODS)
        self.resolution = integer(resolution, "resolution", low=11)
        self.name = str(name)
        self.num_sample_points = integer(num_sample_points, "num_sample_points", low=2)
        self._structure = SystemStructure.build(
            self.inputs, self.outputs, self.rules.compile(self.inputs, self.outputs),
            (self.and_method, self.or_method, self.implication, self.aggregation,
             self.defuzzification),
            [OutputGeometry(v) if v.piecewise_linear else None for v in self.outputs])
        st = self._structure
        self._n_inputs = len(self.inputs)
        self._firing = RuleFiring(st)
        self._fast = compile_fast_paths(self)
        self._array = None

    def __getstate__(self):
        """Pickled without its compiled evaluators (closures), compiled again on load."""
        return {**self.__dict__, "_fast": None, "_array": None}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._fast = compile_fast_paths(self)

    def structure(self):
        """The system's declared structure (read-only).

        Returns
        -------
        SystemStructure
            Variables, rule matrices (MATLAB ``.fis`` convention), operators
            and output geometry; its arrays are not writeable.
        """
        return self._structure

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
            if any(a.shape != arrays[0].shape for a in arrays):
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
        return self.fire(flat).reshape((len(self.rules),) + shape)

    def fire(self, flat):
        """Firing strengths of flat input arrays, without argument checks.

        Parameters
        ----------
        flat : sequence of ndarray
            One 1-D float array of length N per input, NaN-free (values
            outside the universes are clamped by fuzzification).

        Returns
        -------
        ndarray, shape (n_rules, N)
            Rule weights included.  :meth:`firing_strengths` is the checked
            version for any input shapes.
        """
        return self._firing.fire(flat)

    def term_levels(self, strength, output=0):
        """Implied pieces of one output: term indices and their levels.

        Parameters
        ----------
        strength : ndarray, shape (n_rules, N)
            Firing strengths (:meth:`fire`).
        output : int, optional
            Output position (default 0).

        Returns
        -------
        terms : ndarray of int, shape (n_pieces,)
            0-based term index of each piece.  With max aggregation (or sum
            with product implication) these are
            ``structure().consequent_terms[output]``, one piece per term,
            reduced over its rules; with sum aggregation and min implication,
            one piece per rule.
        levels : ndarray, shape (n_pieces, N)
            Cut level (min implication) or scale (product) of each piece.
        """
        return self._firing.term_levels(strength, output)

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
        strength = self.fire([a.reshape(-1) for a in arrays])
        return self._aggregate(strength, o)

    def _aggregate(self, strength, o):
        terms, levels = self.term_levels(strength, o)
        geometry = self._structure.geometry[o]
        if geometry is not None:
            return aggregate_exact(geometry, terms, levels, self.implication, self.aggregation)
        return aggregate_grid(self.outputs[o], terms, levels, self.implication,
                              self.aggregation, self.resolution)

    def evaluate(self, *args, nan="raise", method=None, sample_points=None, **kwargs):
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
        sample_points : int, optional
            None (default): exact.  An integer ``n >= 2`` reproduces MATLAB's
            ``evalfis`` with ``NumSamplePoints = n`` (MATLAB's default is 101,
            :attr:`num_sample_points` for a system read from a ``.fis`` file):
            the aggregated set is sampled at ``n`` evenly spaced points ``y`` of
            the output universe, and the centroid is the discrete
            ``sum(mu y) / sum(mu)``; ``'mom'``, ``'som'`` and ``'lom'`` are the
            mean, smallest and largest sample where ``mu`` is largest
            (``'bisector'`` is not offered on samples).  The midpoint of the
            universe if ``sum(mu) == 0``.

        Returns
        -------
        ndarray or float or dict
            For a single-output system, an array with the broadcast input
            shape (a float for scalar inputs); for several outputs a dict
            ``{name: array}``.

        Raises
        ------
        ValueError
            For NaN inputs (unless ``nan='propagate'``), unknown input names,
            an unknown method or a bad `sample_points`.
        """
        fast = self._fast[1]
        if (fast is not None and method is None and nan == "raise" and not kwargs
                and sample_points is None and len(args) == self._n_inputs):
            for a in args:
                if type(a) not in _SCALAR_TYPES:
                    break
            else:
                return fast(*args)
        method = self.defuzzification if method is None else choice(
            method, "method", DEFUZZ_METHODS)
        if sample_points is not None:
            sample_points = integer(sample_points, "sample_points", low=2)
            choice(method, "method (with sample_points)", SAMPLED_METHODS)
        arrays, bad = self._collect(args, kwargs, nan)
        shape = arrays[0].shape
        any_bad = bool(bad.any())
        flat = [(np.where(bad, 0.5 * sum(v.universe), a) if any_bad else a).reshape(-1)
                for a, v in zip(arrays, self.inputs)]
        results = {}
        batch = self._batch_path(method) if sample_points is None else None
        if flat[0].size == 0:
            values = [np.empty(0) for _ in self.outputs]
        elif batch is not None:
            values = batch(flat)
        else:
            strength = self.fire(flat)
            values = []
            for o, var in enumerate(self.outputs):
                mid = 0.5 * sum(var.universe)
                if sample_points is None:
                    x, f = self._aggregate(strength, o)
                    values.append(_defuzz_points(x, f, method, mid))
                else:
                    x, f = aggregate_sampled(var, *self.term_levels(strength, o),
                                             self.implication, self.aggregation, sample_points)
                    values.append(defuzz_sampled(x, f, method, mid))
        for var, val in zip(self.outputs, values):
            val = (np.where(bad.reshape(-1), np.nan, val) if any_bad else val).reshape(shape)
            results[var.name] = float(val) if val.ndim == 0 else val
        return results[self.outputs[0].name] if len(self.outputs) == 1 else results

    __call__ = evaluate

    def evaluate_array(self, *inputs, xp=None):
        """Crisp output with the array namespace of the inputs (numpy, JAX, ...).

        The same exact capped-segment centroid as the compiled fast path,
        written with array-API operations only (no in-place writes, no
        branching on values), so it runs under ``jax.jit``, inside
        ``jax.lax.scan`` and under ``jax.grad`` (the output is piecewise
        polynomial in the inputs).  Agrees with :meth:`evaluate` to rounding.

        Parameters
        ----------
        *inputs : array or float
            One per input, positionally, any broadcastable shapes; values
            outside the universe are clamped to it.  Integer inputs are cast to
            float64; floating inputs keep their precision (use float64 for the
            stated accuracy, e.g. under ``jax.enable_x64(True)``).
        xp : module, optional
            Array namespace; default
            ``array_api_compat.array_namespace(*inputs)`` (numpy for plain
            numbers).

        Returns
        -------
        array
            Broadcast input shape (0-d for scalar inputs), namespace `xp`.

        Raises
        ------
        TypeError
            If the number of inputs is wrong, or an input term has no array-API
            form (supported: ``trimf``, ``trapmf``, ``gaussmf``, ``gauss2mf``).
        ValueError
            If the system is outside what this path computes exactly: it needs
            one output, min implication, max aggregation, centroid and
            piecewise-linear output terms that overlap at most pairwise (AND
            and OR rules, NOT, weights and both t-norms and s-norms are fine).
            The message names the feature.

        Notes
        -----
        *NaN.* Values cannot raise under tracing: a NaN input gives a NaN
        output at that position (the simulation engines check their outputs
        after the run).  :meth:`evaluate` raises instead.

        Examples
        --------
        >>> from mrcontrol.paper import paper_fuzzy_system
        >>> fis = paper_fuzzy_system()
        >>> float(fis.evaluate_array(0.3, -0.2)) == fis.evaluate(0.3, -0.2)
        True
        """
        if self._array is None:
            self._array = ArrayEvaluator(self)
        return self._array(inputs, xp)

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


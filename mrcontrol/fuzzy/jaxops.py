"""Derivative-friendly ``minimum``, ``maximum`` and ``clip`` for the traced fuzzy evaluation.

The array-API evaluator (:mod:`.arrayeval`) is built from ``min``/``max``
(t-norm and s-norm, aggregation, the capped segments' ``clip``) and the
membership functions' clipping.  JAX's own derivative rules for
``lax.min``/``lax.max`` split ties evenly (``0.5`` to each side), which costs
a few compares, selects and multiplications per operation in every tangent;
through the fuzzy controller that makes the forward-mode derivative several
times the size of the evaluation.

:func:`derivative_friendly` wraps JAX's namespace so that these three
operations keep exactly the same values (the primal is ``jnp.minimum`` etc.)
but carry a one-select tangent:

* ``minimum(a, b)``: ``where(a <= b, da, db)``; ``maximum(a, b)``:
  ``where(a >= b, da, db)`` (at a tie the first argument's, one of the
  one-sided derivatives, instead of their mean);
* ``clip(x, lo, hi)`` and ``minimum``/``maximum`` with a constant:
  ``where(out == x, dx, 0)``.

Any other namespace (numpy, ...) is returned unchanged.
"""

import functools

from array_api_compat import is_jax_namespace

__all__ = ["derivative_friendly"]


def derivative_friendly(xp):
    """`xp`, or for JAX's namespace a proxy with one-select derivative ``min``/``max``/``clip``.

    Parameters
    ----------
    xp : module
        Array namespace (``array_api_compat.array_namespace(...)``).

    Returns
    -------
    namespace
        `xp` itself unless it is JAX's; then an object that delegates every
        name to `xp` except ``minimum``, ``maximum`` and ``clip`` (same values,
        cheaper derivatives; see the module notes).
    """
    if isinstance(xp, _JaxOps) or not is_jax_namespace(xp):
        return xp
    return _jax_ops(xp)


@functools.cache
def _jax_ops(xp):
    return _JaxOps(xp)


class _JaxOps:
    """JAX namespace with custom-JVP ``minimum``, ``maximum`` and ``clip``."""

    def __init__(self, xp):
        import jax

        self._xp = xp
        jnp = xp

        def select(pick, x, y):
            # lax.select where no broadcast or promotion is needed (no nested jit)
            if x.shape == y.shape == pick.shape and x.dtype == y.dtype:
                return jax.lax.select(pick, x, y)
            return jnp.where(pick, x, y)

        def pair(op, first_wins):
            # op(a, b) whose derivative is that of the argument it returns
            @jax.custom_jvp
            def f(a, b):
                return op(a, b)

            @f.defjvp
            def _f_jvp(primals, tangents):
                (a, b), (da, db) = primals, tangents
                return op(a, b), select(first_wins(a, b), da, db)

            return f

        def bounded(op):
            # op(x, constants...) whose derivative is dx where the value is x, else 0
            @functools.partial(jax.custom_jvp, nondiff_argnums=(1, 2))
            def f(x, lo, hi):
                return op(x, lo, hi)

            @f.defjvp
            def _f_jvp(lo, hi, primals, tangents):
                (x,), (dx,) = primals, tangents
                out = op(x, lo, hi)
                return out, select(out == x, dx, jax.lax.full_like(dx, 0))

            return f

        self._pair = {"min": pair(jnp.minimum, lambda a, b: a <= b),
                      "max": pair(jnp.maximum, lambda a, b: a >= b)}
        self._bounded = {"min": bounded(lambda x, lo, hi: jnp.minimum(x, hi)),
                         "max": bounded(lambda x, lo, hi: jnp.maximum(x, lo)),
                         "clip": bounded(lambda x, lo, hi: jnp.clip(x, lo, hi))}

    def __getattr__(self, name):
        return getattr(self._xp, name)

    def _binary(self, kind, a, b):
        if _constant(b):
            return self._bounded[kind](self._xp.asarray(a), b, b)
        if _constant(a):
            return self._bounded[kind](self._xp.asarray(b), a, a)
        return self._pair[kind](a, b)

    def minimum(self, a, b):
        """``xp.minimum`` with the tangent of the smaller argument."""
        return self._binary("min", a, b)

    def maximum(self, a, b):
        """``xp.maximum`` with the tangent of the larger argument."""
        return self._binary("max", a, b)

    def clip(self, x, lo, hi):
        """``xp.clip`` by constant bounds, tangent ``dx`` where the value is `x`, else 0."""
        if not (_constant(lo) and _constant(hi)):
            return self._pair["min"](self._pair["max"](x, lo), hi)
        return self._bounded["clip"](self._xp.asarray(x), float(lo), float(hi))


def _constant(v):
    return isinstance(v, (int, float))

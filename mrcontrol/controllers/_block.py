"""Shared construction of controller blocks (private)."""

from __future__ import annotations

from functools import partial

from ..blocks.checks import real
from ..blocks.declaration import ParameterKeys, make_block, namespace

__all__ = ["static_controller", "check_value", "rebuilt"]


def check_value(value, name, *, low=None, high=None, low_open=False):
    """``value`` as a float after range checks (:func:`mrcontrol.blocks.checks.real`)."""
    return real(value, name, low=low, high=high, low_open=low_open)


def static_controller(law, inputs, output, params, name, *, factory, arguments, ranges,
                      key=(), max_step=None):
    """A static controller block.

    ``law(signals, p)`` gets a dict of input arrays by name and a dict of
    parameter values by their short names, and returns the output array; it
    is written with array operations only (any namespace, broadcasting over
    a batch axis). The block's python-control parameters are
    ``{name}_{short}``, so they never collide inside ``interconnect``, and
    may be overridden per simulation (or set to arrays, one value per batch
    column). ``factory(**arguments, name=new)`` rebuilds the block under
    another name; ``ranges`` maps short names to the constructor's accepted
    range; ``key`` holds the constants the law captures besides parameters;
    ``max_step`` is the fixed step a chattering law needs (see
    :mod:`mrcontrol.blocks`).
    """
    inputs = list(inputs)
    keys = ParameterKeys(name, params)
    # partial of module-level functions, not closures: the block pickles
    return make_block(
        None, partial(_static_output, law, tuple(inputs), keys), inputs=inputs,
        outputs=[output], name=name, params=keys,
        feedthrough={output: tuple(inputs)}, param_ranges=ranges,
        rebuild=partial(rebuilt, factory, arguments),
        key=(factory.__module__, factory.__qualname__, *key), max_step=max_step)


def rebuilt(factory, arguments, name):
    """``factory(**arguments, name=name)``: a block's ``rebuild`` as a ``partial``."""
    return factory(**arguments, name=name)


def _static_output(law, inputs, keys, t, x, u, p):
    xp = namespace(x, u)
    signals = {label: u[k] for k, label in enumerate(inputs)}
    out = xp.asarray(law(signals, keys.values(p)))
    batch = tuple(u.shape[1:])
    return xp.reshape(xp.broadcast_to(out, batch), (1, *batch))

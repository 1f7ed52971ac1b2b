"""Construction shared by the fault and fail-safe blocks (private).

:func:`fault_block` builds a block from its output and update functions
written over the array namespace ``xp`` with parameter values by short name;
the python-control parameter keys, the :class:`~mrcontrol.blocks.BlockInfo`
and ``block.breakpoints`` follow from one set of arguments.
"""

from __future__ import annotations

import math
import numbers
from functools import partial

import control
import numpy as np
import scipy.signal

from ..blocks.checks import block_name, positive, real
from ..blocks.declaration import ParameterKeys, make_block, namespace

__all__ = ["start_time", "duration_or_inf", "active", "rebuilder",
           "delay_realisation", "fault_block", "signal_block"]


def start_time(value, argument="t_start"):
    """A switch time (s): a finite real number >= 0."""
    return real(value, argument, low=0.0)


def duration_or_inf(value, argument="duration"):
    """A duration (s): a real number > 0, or ``inf`` (for ever)."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) \
            and value == math.inf:
        return math.inf
    return positive(value, argument)


def rebuilder(function, *args, **kwargs):
    """``rebuild(name)`` for a block made by ``function(*args, **kwargs, name=name)``.

    A ``partial`` of a module-level function (as every function of these
    blocks): a block pickles when its ``function`` and arguments do.
    """
    return partial(_named_call, function, args, kwargs)


def _named_call(function, args, kwargs, name):
    return function(*args, **kwargs, name=name)


def active(xp, t, start, end=math.inf):
    """Whether ``start <= t < end`` (a 0-d boolean, traced under jit)."""
    t = xp.asarray(t)
    return (t >= start) & (t < end)


def delay_realisation(order, method):
    """``(A, B, C, D)`` of a unit delay: ``order`` equal lags or a Padé approximant."""
    if method == "lags":
        a = order * (np.eye(order, k=-1) - np.eye(order))
        b = np.zeros((order, 1))
        b[0, 0] = order
        c = np.zeros((1, order))
        c[0, -1] = 1.0
        return a, b, c, 0.0
    num, den = control.pade(1.0, order)
    a, b, c, d = scipy.signal.tf2ss(num, den)
    return a, b, c, float(d[0, 0])


def fault_block(kind, name, site, output, *, inputs, outputs, feedthrough, update=None,
                states=(), params=None, ranges=None, constants=(), breakpoints=(),
                rebuild=None):
    """A fault or supervision block (shared by :mod:`.faults` and :mod:`.failsafe`).

    ``output(xp, t, x, u, p)`` and ``update(xp, t, x, u, p)`` (``None``:
    static block) get the array namespace and ``p``, the parameter values by
    short name; ``params`` are their defaults and ``ranges`` their accepted
    ranges (keyword arguments of :func:`mrcontrol.blocks.checks.real_array`), both
    by short name; the python-control keys are ``f"{name}_{short}"``.
    ``feedthrough`` maps each output to the inputs it depends on directly;
    ``constants`` (hashable) complete the key ``(kind, inputs, outputs,
    *constants)``; ``breakpoints`` (switch times, s) become
    ``block.breakpoints``; ``rebuild(name)`` is the same block under another
    name. Returns the :func:`mrcontrol.blocks.make_block` block.
    """
    keys = ParameterKeys(name, dict(params or {}))
    outfcn = partial(_call_xp, output, bool(states), keys.values)
    updfcn = None if update is None else partial(_call_xp, update, True, keys.values)
    block = make_block(
        updfcn, outfcn, inputs=inputs, outputs=outputs, states=states, name=name,
        params=keys,
        feedthrough=feedthrough,
        param_ranges=ranges,
        rebuild=rebuild, key=(kind, tuple(inputs), tuple(outputs), *constants), site=site)
    block.breakpoints = tuple(float(b) for b in breakpoints)
    return block


def _call_xp(function, stateful, values, t, x, u, params):
    """``function(xp, t, x, u, p)`` of a fault block, ``p`` its parameters by short name."""
    xp = namespace(x, u) if stateful else namespace(u)
    return function(xp, t, x, u, values(params))


def signal_block(kind, name, site, signal, output, *, feedthrough=True, **options):
    """A block whose one input and one output are ``signal`` (see :func:`fault_block`)."""
    signal = block_name(signal, "signal")
    return fault_block(kind, block_name(name, "name"), site, output, inputs=[signal],
                       outputs=[signal], feedthrough={signal: (signal,) if feedthrough else ()},
                       **options)

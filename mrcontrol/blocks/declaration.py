"""How mrcontrol blocks declare what the simulation engines need (private).

Every mrcontrol block is a plain :class:`control.NonlinearIOSystem`; this
module attaches a small declaration to it, :class:`BlockInfo`, stored as the
attribute ``block.mrcontrol``:

``feedthrough``
    For each output, the inputs it depends on *directly* (at the same
    instant). An output that depends on the state only has none. The engines
    derive the evaluation order of an interconnect from it; a block without
    a declaration is treated as having every output depend on every input.
``array_api``
    ``True`` when the block's update and output functions are written with
    the array namespace of their arguments (``xp = array_namespace(x, u)``,
    see :func:`namespace`) and broadcast over a trailing batch axis: they then
    run under numpy (python-control, the numpy engine) and JAX (the jax
    engine) alike.
``param_ranges``
    For each python-control parameter key of the block, the range its
    constructor accepts as keyword arguments of
    :func:`mrcontrol.blocks.checks.real_array` (``low``, ``high``, ``low_open``,
    ``high_open``; ``{}`` for any finite value), so that per-scenario
    overrides are checked by the same rule as the constructor's.
``rebuild``
    ``rebuild(name)`` returns the same block built under another name, with
    its parameter keys prefixed by the new name; :func:`renamed` uses it so a
    renamed controller still answers to ``controller_*`` inside a loop.
``key``
    A hashable description of everything the block's functions capture that
    is *not* a python-control parameter (coefficient sets, filter constants,
    signal lists), e.g. ``("skyhook",)`` or ``("choi", repr(model))``. Two
    blocks with the same key and the same parameter keys compute the same
    function, so a compiled simulation is reused when a loop is rebuilt.
    ``None``: the block is identified by its function objects only.
``max_step``
    The largest fixed integration step (s) at which the block's law is
    resolved (a law that chatters needs finer steps); the fixed-step engines
    use the smallest of a system's, and 1 ms (``mrcontrol.config.defaults["engine.step"]``) when
    none declares one.
``site``
    Where a fault or supervision block slots into :func:`mrcontrol.closed_loop`
    (``"sensor"``, ``"command"``, ``"current"``), ``None`` for other blocks.
``update_rows``, ``output_rows``
    The block's functions as written, for a block made with ``rows=True``:
    they return a sequence of rows (one per state or output, each a number
    or an array of the batch shape), and python-control gets them stacked.
    The engines call them directly and never stack and split a block's
    rows again (on a batch of 10,000, the plant's 14 outputs are 1 MB that
    numpy would copy at every evaluation).
``derivative_outputs``
    For a block whose state derivative is among its own outputs (a
    mechanical block that outputs its velocities and accelerations), the
    outputs equal to each state's derivative, in state order. The engines
    then read the derivative from the block's last output call instead of
    calling its update function again, when every input was known at that
    call; :func:`mrcontrol.engine.system_graph` checks the declaration
    against the update function at one point.

Functions of a block are ``f(t, x, u, params)`` with ``x`` of shape
``(n_states,)`` or ``(n_states, N)`` and ``u`` of shape ``(n_inputs,)`` or
``(n_inputs, N)``; ``params`` is the merged parameter dict of the system
(every block's keys, prefixed by block name).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
from array_api_compat import array_namespace

from .checks import block_name

__all__ = ["BlockInfo", "ParameterKeys", "make_block", "block_info", "namespace", "renamed",
           "is_numpy", "sample_time", "stack_rows", "SAMPLE_TIME_ATTRIBUTE"]

#: Attribute of a block that :func:`mrcontrol.sampled` sets to its sample time.
SAMPLE_TIME_ATTRIBUTE = "mrcontrol_sample_time"


def sample_time(block):
    """The sample time (s) of a block marked by :func:`mrcontrol.sampled`, else ``None``.

    Parameters
    ----------
    block : control.InputOutputSystem
        A block (an interconnect is never sampled as a whole).

    Returns
    -------
    float or None
    """
    return getattr(block, SAMPLE_TIME_ATTRIBUTE, None)


@dataclass(frozen=True)
class BlockInfo:
    """What an mrcontrol block declares to the engines (see the module notes)."""

    feedthrough: dict | None = None
    array_api: bool = True
    param_ranges: dict = field(default_factory=dict)
    rebuild: object = None
    key: object = None
    site: str | None = None
    max_step: float | None = None
    update_rows: object = None
    output_rows: object = None
    derivative_outputs: tuple | None = None


class ParameterKeys:
    """A block's python-control parameter keys ``{name}_{short}``, with defaults.

    ``interconnect`` merges every block's parameters into one dict, so each
    block prefixes its own with its name; this is the one place that does.
    """

    def __init__(self, name, defaults):
        self.keys = {short: f"{name}_{short}" for short in defaults}
        #: Default values by python-control key (the block's ``params``).
        self.defaults = {self.keys[short]: value for short, value in defaults.items()}

    def values(self, params):
        """Values by short name from a merged parameter dict (defaults filled in)."""
        return {short: params.get(key, self.defaults[key]) for short, key in self.keys.items()}

    def ranges(self, by_short):
        """Accepted ranges keyed by python-control key (``{}`` where none is given)."""
        return {key: by_short.get(short, {}) for short, key in self.keys.items()}


def stack_rows(rows):
    """One array of shape ``(len(rows),) + batch shape`` from rows that broadcast."""
    xp = namespace(*rows)
    if xp is np:
        shape = getattr(rows[0], "shape", None)
        if shape is not None and all(getattr(r, "shape", None) == shape for r in rows):
            return np.array(rows)   # numpy's constructor: a fraction of np.stack's overhead
        return np.array(np.broadcast_arrays(*rows))
    return xp.stack(xp.broadcast_arrays(*(xp.asarray(r) for r in rows)))


def _stacked(function):
    if function is None:
        return None

    def stacked(t, x, u, params):
        return stack_rows(function(t, x, u, params))

    return stacked


def make_block(updfcn, outfcn, *, inputs, outputs, states=(), name, params=None,
               feedthrough=None, param_ranges=None, rebuild=None, array_api=True, key=None,
               site=None, max_step=None, rows=False, derivative_outputs=None):
    """A :func:`control.nlsys` block with its :class:`BlockInfo` attached.

    ``feedthrough`` maps output names to the inputs they depend on directly;
    ``None`` means every output depends on every input. Outputs not named in
    a given mapping depend on no input. ``name`` is checked first
    (:func:`mrcontrol.blocks.checks.block_name`): a string without dots. With
    ``rows=True``, ``updfcn`` and ``outfcn`` return sequences of rows
    (:attr:`BlockInfo.output_rows`); the block's python-control functions
    stack them (:func:`stack_rows`). ``derivative_outputs`` names, in state
    order, the outputs equal to the states' derivatives (see the module notes).
    """
    name = block_name(name)
    if derivative_outputs is not None:
        derivative_outputs = tuple(derivative_outputs)
        unknown = [o for o in derivative_outputs if o not in outputs]
        if unknown or len(derivative_outputs) != len(states):
            raise ValueError(f"derivative_outputs of block {name!r} must name one output per "
                             f"state ({len(states)}), got {list(derivative_outputs)}")
    update_rows = output_rows = None
    if rows:
        update_rows, output_rows = updfcn, outfcn
        updfcn, outfcn = _stacked(updfcn), _stacked(outfcn)
    inputs, outputs, states = list(inputs), list(outputs), list(states)
    if feedthrough is not None:
        unknown = [o for o in feedthrough if o not in outputs]
        unknown += [i for deps in feedthrough.values() for i in deps if i not in inputs]
        if unknown:
            raise ValueError(f"feedthrough of block {name!r} names unknown signals {unknown}")
        feedthrough = {o: tuple(feedthrough.get(o, ())) for o in outputs}
    sys = control.nlsys(updfcn, outfcn, inputs=inputs, outputs=outputs,
                        states=states if states else None, name=name,
                        params=dict(params or {}))
    sys.mrcontrol = BlockInfo(feedthrough=feedthrough, array_api=array_api,
                              param_ranges=dict(param_ranges or {}), rebuild=rebuild,
                              key=key, site=site, max_step=max_step,
                              update_rows=update_rows, output_rows=output_rows,
                              derivative_outputs=derivative_outputs)
    return sys


def block_info(block):
    """The :class:`BlockInfo` of a block, or ``None`` for a block without one."""
    info = getattr(block, "mrcontrol", None)
    return info if isinstance(info, BlockInfo) else None


_NUMPY_TYPES = (np.ndarray, np.generic, int, float, list, tuple)


def namespace(*arrays):
    """The array namespace of the arguments (``None`` and plain numbers ignored).

    numpy arrays get numpy itself (numpy 2's main namespace follows the
    array API, and is faster than a wrapper on the hot path); anything else
    gets what :func:`array_api_compat.array_namespace` finds (jax.numpy for
    JAX arrays and tracers).
    """
    others = [a for a in arrays if a is not None and not isinstance(a, _NUMPY_TYPES)]
    if not others:
        return np
    return array_namespace(*others)


def is_numpy(xp):
    """True when ``xp`` is numpy's namespace (value checks may then raise)."""
    return xp is np


def renamed(block, name):
    """``block`` under another name; a declared block is rebuilt so its keys follow."""
    if block.name == name:
        return block
    info = block_info(block)
    out = info.rebuild(name) if info is not None and info.rebuild is not None else \
        block.copy(name=name)
    period = sample_time(block)
    if period is not None:                  # a sampled block stays sampled
        setattr(out, SAMPLE_TIME_ATTRIBUTE, period)
    return out

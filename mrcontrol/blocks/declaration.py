"""How a block declares what the simulation engines need: :func:`make_block`.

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
``(n_inputs, N)``. A block's parameter keys are ``<block>_<name>``
(:class:`ParameterKeys`); a block made with ``params`` as a dict gets its own
parameters by short name in ``params``, one made with a :class:`ParameterKeys`
(the toolbox's) gets the merged parameter dict of the system (every block's
keys) and reads its own with :meth:`ParameterKeys.values`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import control
import numpy as np
from array_api_compat import array_namespace

from .checks import _range, block_name, flag, mapping, positive, real_array, sequence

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
    """What an mrcontrol block declares to the engines (see the module notes).

    Raises
    ------
    TypeError, ValueError
        If a field is of a wrong type or value (the message names the field).
    """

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

    def __post_init__(self):
        if self.feedthrough is not None:
            for output, inputs in mapping(self.feedthrough, "feedthrough").items():
                block_name(output, "feedthrough output")
                for item in sequence(inputs, f"feedthrough[{output!r}]"):
                    block_name(item, f"feedthrough[{output!r}] input")
        flag(self.array_api, "array_api")
        for short, ranges in mapping(self.param_ranges, "param_ranges").items():
            _check_ranges(short, ranges)
        for label in ("rebuild", "update_rows", "output_rows"):
            value = getattr(self, label)
            if value is not None and not callable(value):
                raise TypeError(f"{label} must be a callable or None, got {value!r}")
        _check_key(self.key)
        if self.site is not None and self.site not in SITES:
            raise ValueError(f"site must be None or one of {', '.join(map(repr, SITES))}, "
                             f"got {self.site!r}")
        if self.max_step is not None:
            positive(self.max_step, "max_step")
        if self.derivative_outputs is not None:
            for item in sequence(self.derivative_outputs, "derivative_outputs"):
                block_name(item, "derivative_outputs item")


#: Where a fault or supervision block slots into the closed loop (:attr:`BlockInfo.site`).
SITES = ("sensor", "command", "current")

_RANGE_KEYS = ("low", "high", "low_open", "high_open")

def _check_ranges(short, ranges):
    """One entry of ``param_ranges``: keyword arguments of ``real_array``."""
    where = f"param_ranges[{short!r}]"
    ranges = mapping(ranges, where)
    unknown = [k for k in ranges if k not in _RANGE_KEYS]
    if unknown:
        raise ValueError(f"{where} must take keys among {', '.join(_RANGE_KEYS)}, got "
                         f"{unknown}")
    try:
        _range(*(ranges.get(k, False if k.endswith("open") else None) for k in _RANGE_KEYS))
    except (TypeError, ValueError) as error:
        raise type(error)(f"{where}: {error}") from None


def _check_key(key, depth=0):
    """A block key: hashable, without NaN (a key with a NaN never equals its rebuild's).

    Infinities stay: a constant may be one (a dropout that never ends).
    """
    if depth == 0:
        try:
            hash(key)
        except TypeError:
            raise TypeError(f"key must be hashable, got {key!r}") from None
    if isinstance(key, (tuple, frozenset)) and depth < 8:
        for item in key:
            _check_key(item, depth + 1)
    elif isinstance(key, (float, complex, np.inexact)) and np.isnan(key):
        raise ValueError(f"key must hold no NaN (it would never equal itself), got {key!r}")


def _check_defaults(defaults, name):
    """Parameter defaults by short name: identifiers to finite real numbers or arrays."""
    for short, value in mapping(defaults, name).items():
        block_name(short, f"{name} key")
        real_array(value, f"{name}[{short!r}]")


class ParameterKeys:
    """A block's python-control parameter keys ``{name}_{short}``, with defaults.

    ``interconnect`` merges every block's parameters into one dict, so each
    block prefixes its own with its name; this is the one place that does
    (:func:`make_block` uses it for a block's ``params``).

    Parameters
    ----------
    name : str
        Block name.
    defaults : dict
        Default value of each parameter by short name.
    """

    def __init__(self, name, defaults):
        block_name(name)
        _check_defaults(defaults, "defaults")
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
    """One array of shape ``(len(rows),) + batch shape`` from rows that broadcast.

    Parameters
    ----------
    rows : sequence
        One row per state or output: numbers or arrays of the batch shape
        (numpy or JAX).

    Returns
    -------
    array
        Of the rows' namespace.
    """
    if not isinstance(rows, (list, tuple)):
        rows = sequence(rows, "rows")
    if not rows:
        raise ValueError("rows must hold at least one row, got none")
    try:
        xp = namespace(*rows)
    except TypeError:
        raise TypeError(f"rows must be numbers or arrays, got {rows!r}") from None
    if xp is np:
        shape = getattr(rows[0], "shape", None)
        if shape is not None and all(getattr(r, "shape", None) == shape for r in rows):
            out = np.array(rows)    # numpy's constructor: a fraction of np.stack's overhead
        else:
            try:
                out = np.array(np.broadcast_arrays(*rows))
            except ValueError:
                raise ValueError("rows must broadcast to one batch shape, got shapes "
                                 f"{[np.shape(r) for r in rows]}") from None
        if out.dtype.kind not in "biufc":
            raise TypeError(f"rows must be numbers or arrays of them, got {rows!r}")
        return out
    return xp.stack(xp.broadcast_arrays(*(xp.asarray(r) for r in rows)))


def _stacked(function, t, x, u, params):
    """``function``'s rows stacked (``partial(_stacked, f)``: a block function that pickles)."""
    return stack_rows(function(t, x, u, params))


def _own_parameters(function, keys, t, x, u, params):
    """``function`` called with the block's own parameters by short name (see ``_stacked``)."""
    return function(t, x, u, keys.values(params))


def _no_update(t, x, u, params):
    """The update function of a block without states (python-control's is a lambda)."""
    return np.zeros(0)


def _remake(arguments, name):
    return make_block(**arguments, name=name)


def make_block(updfcn, outfcn, *, inputs, outputs, states=(), name, params=None,
               feedthrough=None, param_ranges=None, rebuild=None, array_api=True, key=None,
               site=None, max_step=None, rows=False, derivative_outputs=None):
    """A :func:`control.nlsys` block that every engine runs, with its :class:`BlockInfo`.

    Parameters
    ----------
    updfcn, outfcn : callable or None
        ``f(t, x, u, params)``: the state derivative and the outputs, as for
        :func:`control.nlsys` (``updfcn`` ``None`` for a static block,
        ``outfcn`` ``None`` to output the states). ``x`` and ``u`` have
        shape ``(n,)`` or ``(n, N)`` (a batch of ``N`` scenarios); written
        with ``xp = namespace(x, u)`` instead of numpy, they run on JAX too
        and differentiate. ``params`` is a dict of the block's own
        parameters by short name (``params["c"]``), per-simulation values
        and batch arrays included.
    inputs, outputs, states : sequence of str
        Signal and state names.
    name : str
        Block name, a string without dots
        (:func:`mrcontrol.blocks.checks.block_name`).
    params : dict or ParameterKeys, optional
        The block's parameters by short name with their defaults, e.g.
        ``{"c": 3000.0}``. Their python-control keys are ``{name}_{short}``
        (``mine_c``), as for every block of the toolbox, so inside an
        interconnect they never collide with another block's, and a block
        that :func:`mrcontrol.closed_loop` renames ``controller`` answers
        to ``controller_c``. A :class:`ParameterKeys` gives the keys
        directly: the functions then get python-control's merged parameter
        dict and read their values with :meth:`ParameterKeys.values` (the
        toolbox's blocks do so).
    feedthrough : dict, optional
        Output name to the inputs it depends on directly; outputs not named
        depend on no input. ``None``: every output on every input (a block
        without direct feedthrough should say so, or a loop through it is an
        algebraic loop).
    param_ranges : dict, optional
        Short parameter name to its accepted range, as keyword arguments of
        :func:`mrcontrol.blocks.checks.real_array` (``{"low": 0.0}``);
        per-simulation values are checked against it.
    rebuild : callable, optional
        ``rebuild(name)``: the same block under another name
        (:func:`renamed`); by default, for ``params`` given as a dict, the
        block is made again with the same arguments.
    array_api : bool, optional
        ``True`` (default) when the functions are generic over the array
        namespace and broadcast over a trailing batch axis (the JAX engine
        refuses a block that says ``False``).
    key, site, max_step
        See :class:`BlockInfo`; ``key`` defaults to the functions
        themselves.
    rows : bool, optional
        ``True``: ``updfcn`` and ``outfcn`` return sequences of rows
        (:attr:`BlockInfo.output_rows`), stacked for python-control
        (:func:`stack_rows`).
    derivative_outputs : sequence of str, optional
        The outputs equal to the states' derivatives, in state order (see
        the module notes).

    Returns
    -------
    control.NonlinearIOSystem
        With the declaration as its attribute ``mrcontrol``.

    Raises
    ------
    ValueError, TypeError
        If an argument is of a wrong value or type (the message names it),
        e.g. ``name`` is not a block name, or ``feedthrough``,
        ``param_ranges`` or ``derivative_outputs`` name unknown signals or
        parameters.

    Examples
    --------
    >>> import mrcontrol
    >>> from mrcontrol.blocks import make_block, namespace
    >>> def law(t, x, u, params):
    ...     return namespace(x, u).stack([-params["c"] * u[0]])
    >>> ctrl = make_block(None, law, inputs=["v_s"], outputs=["F_desired"], name="mine",
    ...                   params={"c": 3000.0}, feedthrough={"F_desired": ["v_s"]})
    >>> ctrl.params
    {'mine_c': 3000.0}
    >>> sorted(k for k in mrcontrol.closed_loop(ctrl).params if k.startswith("controller"))
    ['controller_c']
    """
    name = block_name(name)
    for label, function in (("updfcn", updfcn), ("outfcn", outfcn)):
        if function is not None and not callable(function):
            raise TypeError(f"{label} must be a callable f(t, x, u, params) or None, "
                            f"got {function!r}")
    for label, names in (("inputs", inputs), ("outputs", outputs), ("states", states)):
        for item in sequence(names, label):
            block_name(item, f"{label} item")
    own = not isinstance(params, ParameterKeys)
    if own and params is not None and not isinstance(params, dict):
        raise TypeError("params must be a dict of defaults by short name or a ParameterKeys, "
                        f"got {type(params).__name__}")
    if own and params is not None:
        _check_defaults(params, "params")
    if param_ranges is not None:        # its entries: checked by BlockInfo
        mapping(param_ranges, "param_ranges")
    if feedthrough is not None:
        for output, deps in mapping(feedthrough, "feedthrough").items():
            sequence(deps, f"feedthrough[{output!r}]")
    if derivative_outputs is not None:
        derivative_outputs = sequence(derivative_outputs, "derivative_outputs")
    if rebuild is not None and not callable(rebuild):
        raise TypeError(f"rebuild must be a callable rebuild(name) or None, got {rebuild!r}")
    flag(array_api, "array_api")
    flag(rows, "rows")
    if own and rebuild is None:
        arguments = dict(updfcn=updfcn, outfcn=outfcn, inputs=inputs, outputs=outputs,
                         states=states, params=params, feedthrough=feedthrough,
                         param_ranges=param_ranges, array_api=array_api, key=key, site=site,
                         max_step=max_step, rows=rows, derivative_outputs=derivative_outputs)
        rebuild = partial(_remake, arguments)

    keys = ParameterKeys(name, dict(params or {})) if own else params
    unknown = [short for short in (param_ranges or {}) if short not in keys.keys]
    if unknown:
        raise ValueError(f"param_ranges of block {name!r} names unknown parameters {unknown}; "
                         f"its parameters are {list(keys.keys)}")
    if own and keys.keys:
        if key is None:     # the functions as written identify the block, not the wrappers
            key = ("functions", updfcn, outfcn)
        updfcn, outfcn = (None if f is None else partial(_own_parameters, f, keys)
                          for f in (updfcn, outfcn))
    if derivative_outputs is not None:
        derivative_outputs = tuple(derivative_outputs)
        unknown = [o for o in derivative_outputs if o not in outputs]
        if unknown or len(derivative_outputs) != len(states):
            raise ValueError(f"derivative_outputs of block {name!r} must name one output per "
                             f"state ({len(states)}), got {list(derivative_outputs)}")
    update_rows = output_rows = None
    if rows:
        update_rows, output_rows = updfcn, outfcn
        updfcn, outfcn = (None if f is None else partial(_stacked, f) for f in (updfcn, outfcn))
    inputs, outputs, states = list(inputs), list(outputs), list(states)
    if feedthrough is not None:
        unknown = [o for o in feedthrough if o not in outputs]
        unknown += [i for deps in feedthrough.values() for i in deps if i not in inputs]
        if unknown:
            raise ValueError(f"feedthrough of block {name!r} names unknown signals {unknown}")
        feedthrough = {o: tuple(feedthrough.get(o, ())) for o in outputs}
    sys = control.nlsys(updfcn, outfcn, inputs=inputs, outputs=outputs,
                        states=states if states else None, name=name,
                        params=dict(keys.defaults))
    if updfcn is None and not states:
        sys.updfcn = _no_update     # python-control's own: a lambda, which does not pickle
    sys.mrcontrol = BlockInfo(feedthrough=feedthrough, array_api=array_api,
                              param_ranges=keys.ranges(dict(param_ranges or {})),
                              rebuild=rebuild, key=key, site=site, max_step=max_step,
                              update_rows=update_rows, output_rows=output_rows,
                              derivative_outputs=derivative_outputs)
    return sys


def block_info(block):
    """The :class:`BlockInfo` of a block, or ``None`` for a block without one.

    Parameters
    ----------
    block : control.InputOutputSystem
        A block (made with :func:`make_block`, or any other).

    Returns
    -------
    BlockInfo or None
    """
    info = getattr(block, "mrcontrol", None)
    return info if isinstance(info, BlockInfo) else None


_NUMPY_TYPES = (np.ndarray, np.generic, int, float, list, tuple)


def namespace(*arrays):
    """The array namespace of the arguments (``None`` and plain numbers ignored).

    numpy arrays get numpy itself (numpy 2's main namespace follows the
    array API, and is faster than a wrapper on the hot path); anything else
    gets what :func:`array_api_compat.array_namespace` finds (jax.numpy for
    JAX arrays and tracers).

    Parameters
    ----------
    *arrays
        A block function's arguments, e.g. ``namespace(x, u)``.

    Returns
    -------
    module
        The array namespace (``numpy`` or, under JAX, ``jax.numpy``).
    """
    others = [a for a in arrays if a is not None and not isinstance(a, _NUMPY_TYPES)]
    if not others:
        return np
    return array_namespace(*others)


def is_numpy(xp):
    """True when ``xp`` is numpy's namespace (value checks may then raise).

    Parameters
    ----------
    xp : module
        An array namespace, as :func:`namespace` returns.

    Returns
    -------
    bool
    """
    return xp is np


def renamed(block, name):
    """``block`` under another name; a declared block is rebuilt so its keys follow.

    Parameters
    ----------
    block : control.NonlinearIOSystem
        A block. One made with :func:`make_block` is rebuilt under ``name``
        (its parameter keys become ``{name}_{short}``); any other is copied
        under ``name`` with its keys unchanged. A sampled block stays sampled.
    name : str
        The new name.

    Returns
    -------
    control.NonlinearIOSystem
    """
    if not isinstance(block, control.InputOutputSystem):
        raise TypeError(f"block must be a control.InputOutputSystem, got {block!r}")
    block_name(name)
    if block.name == name:
        return block
    info = block_info(block)
    out = info.rebuild(name) if info is not None and info.rebuild is not None else \
        block.copy(name=name)
    # attribute declarations (mrcontrol_*: sample time, stiff states) follow the block
    for key, value in vars(block).items():
        if key.startswith("mrcontrol_"):
            setattr(out, key, value)
    return out

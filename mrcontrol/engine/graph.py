"""The evaluation graph of a python-control system, read from its interconnect.

:func:`system_graph` flattens any :class:`control.NonlinearIOSystem` -- one
block, an :func:`control.interconnect` of blocks, or interconnects nested in
each other -- into its leaf blocks and the linear maps between their signals,
exactly as python-control's ``connect_map``, ``input_map`` and
``output_map`` state them. From each leaf's direct feedthrough (declared by
mrcontrol blocks, read from ``D`` for linear blocks, *all outputs on all
inputs* for any other block) it derives an evaluation schedule: the order in
which block output functions are called so that every output is computed
from inputs that are already known. A block whose outputs become known at
different stages (the plant: its displacements from the state alone, its
accelerations once the damper force is known) is called once per stage. A
cycle of direct feedthrough is an algebraic loop, reported with the names of
the blocks in it.

A block declares states that are stiff (their local rates far above what an
explicit step of about 1 ms follows, e.g. a Bouc-Wen hysteretic variable) by
the names in its attribute ``mrcontrol_stiff_states`` (:data:`STIFF_ATTRIBUTE`,
read by :func:`stiff_states`); a system with such a block is integrated by a
linearly implicit scheme when no ``solver`` is chosen
(:data:`mrcontrol.engine.solvers.STIFF_SOLVER`).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..blocks.declaration import block_info, namespace, sample_time

__all__ = ["Leaf", "SystemGraph", "system_graph", "AlgebraicLoopError", "sampled_blocks",
           "stiff_states", "STIFF_ATTRIBUTE"]

#: Attribute of a block naming its stiff states (a sequence of state names).
STIFF_ATTRIBUTE = "mrcontrol_stiff_states"


def stiff_states(block):
    """The names of the states a block declares stiff (its :data:`STIFF_ATTRIBUTE`).

    Parameters
    ----------
    block : control.InputOutputSystem
        A block (an interconnect declares nothing itself).

    Returns
    -------
    tuple of str
        Empty for a block that declares none.

    Raises
    ------
    ValueError
        If the attribute names a state the block does not have.
    """
    names = getattr(block, STIFF_ATTRIBUTE, None)
    if names is None:
        return ()
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    labels = list(getattr(block, "state_labels", []) or [])
    unknown = [s for s in names if s not in labels]
    if unknown:
        raise ValueError(f"block {block.name!r} declares stiff states {unknown} that it does "
                         f"not have; its states are {labels}")
    return names


class AlgebraicLoopError(ValueError):
    """The system's blocks form a loop of direct feedthrough."""


@dataclass
class Leaf:
    """One leaf block of a flattened system.

    Attributes
    ----------
    block : control.NonlinearIOSystem
        The block.
    name : str
        Its name, made unique by its path in nested interconnects.
    updfcn, outfcn : callable or None
        ``f(t, x, u, params)``; ``updfcn`` is ``None`` for a static block.
        For a block made with rows (:attr:`mrcontrol.blocks.BlockInfo.output_rows`)
        they return a sequence of rows, else one array of rows.
    depends : list of tuple of int
        For each output, the indices of the inputs it depends on directly.
    states : slice
        The block's rows in the system state.
    array_api : bool
        Whether its functions run on any array namespace (JAX included).
    key : object
        Hashable description of the block's computation (see
        :mod:`mrcontrol.blocks`).
    sample_time : float or None
        Sample time (s) of a block whose outputs are held between samples
        (:func:`mrcontrol.sampled`), ``None`` for a continuous block.
    derivative_outputs : tuple of int or None
        Indices of the outputs equal to the state derivative, in state order,
        for a continuous block that declares them
        (:attr:`mrcontrol.blocks.BlockInfo.derivative_outputs`).
    stiff : tuple of int
        Indices (in the block's state) of the states it declares stiff
        (:func:`stiff_states`).
    """

    block: object
    name: str
    updfcn: object
    outfcn: object
    depends: list
    states: slice
    array_api: bool
    key: object
    sample_time: float | None = None
    derivative_outputs: tuple | None = None
    stiff: tuple = ()


def _linear_functions(sys):
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))

    def updfcn(t, x, u, params):
        xp = namespace(x, u)
        return xp.asarray(A) @ x + xp.asarray(B) @ u

    def outfcn(t, x, u, params):
        xp = namespace(x, u)
        return xp.asarray(C) @ x + xp.asarray(D) @ u

    depends = [tuple(int(j) for j in np.flatnonzero(D[k])) for k in range(D.shape[0])]
    key = ("lti", A.tobytes(), B.tobytes(), C.tobytes(), D.tobytes(), A.shape, D.shape)
    return (updfcn if sys.nstates else None), outfcn, depends, key


def _leaf(sys, name, start):
    if not sys.isctime():
        raise ValueError(f"block {name!r} is a discrete-time system; the engines simulate "
                         "continuous-time systems only (use engine='python-control')")
    n_in, n_out = sys.ninputs, sys.noutputs
    info = block_info(sys)
    if isinstance(sys, control.StateSpace):
        updfcn, outfcn, depends, key = _linear_functions(sys)
        array_api = True
    else:
        rows = info is not None and info.output_rows is not None
        updfcn = (info.update_rows if rows else sys.updfcn) if sys.nstates else None
        outfcn = info.output_rows if rows else sys.outfcn
        if outfcn is None:
            def outfcn(t, x, u, params, _n=n_out):
                return x[:_n]
        if info is not None and info.feedthrough is not None:
            labels = sys.input_labels
            depends = [tuple(labels.index(s) for s in info.feedthrough[o])
                       for o in sys.output_labels]
        else:
            depends = [tuple(range(n_in))] * n_out
        array_api = info is not None and info.array_api
        key = info.key if info is not None and info.key is not None else \
            ("functions", sys.updfcn, sys.outfcn)
        key = (key, tuple(sorted(sys.params)), tuple(sys.input_labels),
               tuple(sys.output_labels), sys.nstates)
    period = sample_time(sys)
    derivative = None
    if info is not None and info.derivative_outputs and sys.nstates and period is None:
        derivative = _checked_derivative_outputs(sys, name, info.derivative_outputs)
    stiff = tuple(sys.state_labels.index(s) for s in stiff_states(sys))
    return Leaf(block=sys, name=name, updfcn=updfcn, outfcn=outfcn, depends=depends,
                states=slice(start, start + sys.nstates), array_api=array_api, key=key,
                sample_time=period, derivative_outputs=derivative, stiff=stiff)


def _checked_derivative_outputs(sys, name, names):
    """Output indices of a block's declared state derivative, checked at one point."""
    rows = tuple(sys.output_labels.index(o) for o in names)
    x = 0.01 * (1.0 + np.arange(sys.nstates)) / sys.nstates
    u = 0.1 * (1.0 + np.arange(sys.ninputs)) / max(sys.ninputs, 1)
    params = dict(sys.params)
    dx = np.asarray(sys.updfcn(0.0, x, u, params), dtype=float).reshape(-1)
    out = np.asarray(sys.outfcn(0.0, x, u, params), dtype=float).reshape(-1)[list(rows)]
    if not np.allclose(out, dx, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(dx).max())):
        raise ValueError(f"block {name!r} declares derivative_outputs {list(names)}, but its "
                         f"update function gives {dx.tolist()} where those outputs are "
                         f"{out.tolist()}")
    return rows


class _Flat:
    """Leaves, and linear combinations for leaf inputs and system outputs.

    A combination is a dict ``{("y", leaf, k) | ("u", m): gain}`` over leaf
    outputs and the system's own inputs.
    """

    def __init__(self, leaves, leaf_inputs, outputs):
        self.leaves = leaves              # list of Leaf
        self.leaf_inputs = leaf_inputs    # list (per leaf) of list (per input) of combos
        self.outputs = outputs            # list of combos


def _add(target, combo, gain=1.0):
    for term, value in combo.items():
        target[term] = target.get(term, 0.0) + gain * value


def _flatten(sys, prefix, start):
    if not isinstance(sys, control.InterconnectedSystem):
        leaf = _leaf(sys, prefix or sys.name, start)
        inputs = [{("u", j): 1.0} for j in range(sys.ninputs)]
        outputs = [{("y", 0, k): 1.0} for k in range(sys.noutputs)]
        return _Flat([leaf], [inputs], outputs)
    leaves, leaf_inputs, sub_outputs, sub_inputs = [], [], [], []
    offset = start
    for sub in sys.syslist:
        flat = _flatten(sub, f"{prefix}{sub.name}" if not prefix else f"{prefix}.{sub.name}",
                        offset)
        offset += sub.nstates
        base = len(leaves)
        leaves += flat.leaves
        # Re-index the sub-system's leaf terms; its own inputs stay as ("s", n_sub, j).
        n_sub = len(sub_inputs)

        def shift(combo, base=base, n_sub=n_sub):
            out = {}
            for term, value in combo.items():
                key = ("y", term[1] + base, term[2]) if term[0] == "y" else ("s", n_sub, term[1])
                out[key] = out.get(key, 0.0) + value
            return out

        leaf_inputs += [[shift(c) for c in per_leaf] for per_leaf in flat.leaf_inputs]
        sub_outputs.append([shift(c) for c in flat.outputs])
        sub_inputs.append(sub.ninputs)
    # Sub-system inputs from the connection maps: u_all = connect_map y_all + input_map u.
    y_all = [combo for outs in sub_outputs for combo in outs]
    u_index = [(n, j) for n, count in enumerate(sub_inputs) for j in range(count)]
    u_all = []
    for row in range(len(u_index)):
        combo = {}
        for col in np.flatnonzero(sys.connect_map[row]):
            _add(combo, y_all[col], sys.connect_map[row, col])
        for col in np.flatnonzero(sys.input_map[row]):
            combo[("u", int(col))] = combo.get(("u", int(col)), 0.0) + sys.input_map[row, col]
        u_all.append(combo)
    position = {key: k for k, key in enumerate(u_index)}

    def resolve(combo, depth=0):
        # Replace sub-system inputs ("s", n, j) by their combinations (pass-through).
        if depth > len(u_index) + 1:
            raise AlgebraicLoopError(
                f"interconnect {sys.name!r} has a loop of pure pass-through connections")
        out = {}
        for term, value in combo.items():
            if term[0] == "s":
                _add(out, resolve(u_all[position[(term[1], term[2])]], depth + 1), value)
            else:
                out[term] = out.get(term, 0.0) + value
        return out

    leaf_inputs = [[resolve(c) for c in per_leaf] for per_leaf in leaf_inputs]
    n_y = len(y_all)
    outputs = []
    for row in range(sys.output_map.shape[0]):
        combo = {}
        for col in np.flatnonzero(sys.output_map[row]):
            gain = sys.output_map[row, col]
            _add(combo, y_all[col] if col < n_y else u_all[col - n_y], gain)
        outputs.append(resolve(combo))
    return _Flat(leaves, leaf_inputs, outputs)


def _clean(combo):
    return tuple(sorted((term, float(g)) for term, g in combo.items() if g != 0.0))


class SystemGraph:
    """Flattened system with its evaluation schedule (see :func:`system_graph`).

    Attributes
    ----------
    system : control.NonlinearIOSystem
        The system it was read from.
    leaves : list of Leaf
        Leaf blocks, in the order of the system's state vector.
    leaf_inputs : list of list of tuple
        For each leaf and input, ``((term, gain), ...)`` with terms
        ``("y", leaf, output)`` or ``("u", system input)``.
    outputs : list of tuple
        The same for each system output.
    schedule : list of (int, tuple of int)
        ``(leaf, outputs taken)`` in evaluation order.
    nstates : int
        Number of states of the system.
    sampled : tuple of int
        Leaves whose outputs are held between samples.
    stiff : tuple of int
        The system states that blocks declare stiff (:func:`stiff_states`).
    key : tuple
        Structural key: equal for systems that compute the same function.
    """

    def __init__(self, system):
        flat = _flatten(system, "", 0)
        self.system = system
        self.leaves = flat.leaves
        self.leaf_inputs = [[_clean(c) for c in per_leaf] for per_leaf in flat.leaf_inputs]
        self.outputs = [_clean(c) for c in flat.outputs]
        self.nstates = system.nstates
        self.schedule = self._schedule()
        self.sampled = tuple(b for b, leaf in enumerate(self.leaves)
                             if leaf.sample_time is not None)
        self.stiff = tuple(leaf.states.start + k for leaf in self.leaves for k in leaf.stiff)
        self.key = (tuple(leaf.key for leaf in self.leaves), self.sampled, self.stiff,
                    tuple(tuple(c) for c in self.leaf_inputs), tuple(self.outputs),
                    tuple(self.schedule))

    def _schedule(self):
        known, schedule = set(), []
        pending = {(b, k) for b, leaf in enumerate(self.leaves)
                   for k in range(len(leaf.depends))}
        while pending:
            ready = sorted(
                (b, k) for b, k in pending
                if all(term in known for j in self.leaves[b].depends[k]
                       for term, _ in self.leaf_inputs[b][j] if term[0] == "y"))
            if not ready:
                raise AlgebraicLoopError(self._loop_message(pending))
            for b in sorted({b for b, _ in ready}):
                taken = tuple(k for bb, k in ready if bb == b)
                schedule.append((b, taken))
            known.update(("y", b, k) for b, k in ready)
            pending.difference_update(ready)
        return schedule

    def _loop_message(self, pending):
        names = sorted({self.leaves[b].name for b, _ in pending})
        return ("algebraic loop: the outputs of blocks " + ", ".join(map(repr, names))
                + " depend on each other at the same instant (direct feedthrough); break "
                "the loop with a block that has state (a sensor filter, a lag), or declare "
                "which outputs do not depend on which inputs (mrcontrol.blocks.make_block)")

    def unsupported(self):
        """Leaves that cannot run on non-numpy namespaces (JAX)."""
        return [leaf.name for leaf in self.leaves if not leaf.array_api]

    def params(self):
        """The merged parameter defaults of every leaf (python-control's rule)."""
        merged = {}
        for leaf in self.leaves:
            merged.update(leaf.block.params)
        merged.update(getattr(self.system, "params", {}) or {})
        return merged

    def param_ranges(self):
        """Accepted range of every parameter key that declares one."""
        ranges = {}
        for leaf in self.leaves:
            info = block_info(leaf.block)
            if info is not None:
                ranges.update(info.param_ranges)
        return ranges


_CACHE = {}


def system_graph(system):
    """The :class:`SystemGraph` of a python-control system (cached per object).

    Parameters
    ----------
    system : control.NonlinearIOSystem
        One block or an interconnect (nested interconnects are flattened).

    Returns
    -------
    SystemGraph

    Raises
    ------
    AlgebraicLoopError
        If the blocks form a loop of direct feedthrough; the message names
        the blocks.
    TypeError
        If ``system`` is not a python-control I/O system.
    """
    if not isinstance(system, control.NonlinearIOSystem):
        raise TypeError("system must be a python-control I/O system (NonlinearIOSystem or "
                        f"StateSpace), got {type(system).__name__}")
    cached = _CACHE.get(id(system))
    if cached is not None and cached[0] is system:
        return cached[1]
    graph = SystemGraph(system)
    if len(_CACHE) > 256:
        _CACHE.clear()
    _CACHE[id(system)] = (system, graph)
    return graph


def sampled_blocks(system):
    """Names of the sampled blocks in a system, with their sample times.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        A block or an interconnect (nested ones included).

    Returns
    -------
    dict
        ``{block name: sample time in s}``; empty for a continuous system.
    """
    graph = system_graph(system)
    return {graph.leaves[b].name: graph.leaves[b].sample_time for b in graph.sampled}

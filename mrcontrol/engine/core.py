"""One right-hand side and one RK4 scheme for every engine.

:func:`make_functions` turns a :class:`~mrcontrol.engine.graph.SystemGraph`
into ``derivative(t, x, u, params)`` and ``outputs(t, x, u, params, rows)``
over batches (``x`` of shape ``(n_states, N)``, ``u`` a list of ``(N,)``
external inputs), written with the array namespace ``xp`` given (numpy or
jax.numpy): each stage calls the blocks' own output functions in the
schedule's order, forms every block input from the interconnect's linear
maps, then calls the update functions.

:class:`TimeGrid` is the fixed-step grid of classical Runge-Kutta: output
samples every ``dt``, ``dt / step`` steps between samples, each step cut
where a road (or fault) breakpoint falls inside it, so that no jump is ever
integrated across; the sub-steps of an output interval are padded to the
same count with zero-length steps (which change nothing), so the compiled
loop has fixed shapes. :func:`rk4_step` is one step; :func:`sample_flags` marks the sub-steps that
end on a sample instant of a sampled block (its held outputs are renewed
there).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["make_functions", "TimeGrid", "rk4_step", "sample_flags", "sample_instants"]


def make_functions(graph, xp, materialize=False):
    """``(derivative, outputs, sample)`` of a system graph for the namespace ``xp``.

    ``derivative(t, x, u, params, held=(), rows=None)`` and ``outputs(t, x,
    u, params, rows, held=())`` take the held outputs of the graph's sampled leaves
    (:attr:`SystemGraph.sampled`) in place of calling their output functions;
    with ``rows``, ``derivative`` also returns those system outputs from the
    same evaluation (``(dx, outputs)``), which is how the engines record the
    outputs at the start of a step without evaluating the loop again;
    ``sample(t, x, u, params)`` computes those outputs afresh (a tuple of
    ``(n_outputs, N)`` arrays, one per sampled leaf).

    With ``materialize`` (JAX only), each block's outputs are computed once per
    evaluation and stored, as the numpy engine does. XLA's fusion on a CPU
    copies an elementwise producer into every fusion that consumes it, so a
    block output read by several others was computed again in each: in the
    paper's fuzzy loop the whole controller ran in four fused loops per stage.
    A conditional is a boundary that XLA does not fuse across, so each block's
    outputs pass through one, ``lax.cond`` on ``isfinite(t)``, whose other
    branch (never taken: the engines' times are finite) gives NaN outputs
    (integer outputs unchanged). On a chunk of 512 scenarios this halves the
    elementwise operations of the compiled loop (2,402 to 1,212) and took the
    fuzzy loop from 1.37 to 0.90 ms per scenario on one thread; for a single
    scenario it saved nothing measurable, and the JAX engine passes it for
    its rows layout only (``backends.ROWS_FROM`` scenarios and more).
    ``benchmarks/engine_costs.py`` prints these figures.
    """
    leaves, schedule, leaf_inputs = graph.leaves, graph.schedule, graph.leaf_inputs
    stored = _stored_outputs(xp) if materialize else None
    # rows of one shape into one array: numpy's constructor has a fraction of
    # np.stack's overhead (measured 0.8 against 7.6 us for two rows of one value)
    stack = np.array if xp is np else xp.stack
    stateful = [b for b, leaf in enumerate(leaves) if leaf.updfcn is not None]
    sampled = {b: j for j, b in enumerate(graph.sampled)}
    # Blocks whose inputs are all known at their last output call: their update
    # function gets the same input array (built once per evaluation, not twice),
    # or is not called where the block declares its derivative among its outputs.
    known, complete = set(), {}
    for b, taken in schedule:
        complete[b] = all(term in known for terms in leaf_inputs[b] for term, _ in terms
                          if term[0] == "y")
        known.update(("y", b, k) for k in taken)
    reuse = {b for b in stateful if complete.get(b)}

    def combine(terms, y, u, zero):
        total = None
        for term, gain in terms:
            value = y[term[1]][term[2]] if term[0] == "y" else u[term[1]]
            if value is None:
                continue          # not known yet, and not needed by the outputs taken
            value = value if gain == 1.0 else gain * value
            total = value if total is None else total + value
        return zero if total is None else total

    def row(value, zero):
        # one row of the batch shape (a block's rows may be numbers or broadcast)
        shape = getattr(value, "shape", None)
        return value if shape == zero.shape else xp.broadcast_to(xp.asarray(value), zero.shape)

    def block_inputs(b, y, u, zero):
        rows = [combine(terms, y, u, zero) for terms in leaf_inputs[b]]
        if not rows:
            return xp.zeros((0, zero.shape[0]))
        return stack([row(r, zero) for r in rows])

    def signals(t, x, u, params, held=(), fresh=None, renew=None, inputs=None):
        zero = xp.zeros(x.shape[1:])
        y = [[None] * len(leaf.depends) for leaf in leaves]
        for b, taken in schedule:
            leaf = leaves[b]
            if held and b in sampled and renew is None:
                out = held[sampled[b]]
            else:
                u_b = block_inputs(b, y, u, zero)
                out = leaf.outfcn(t, x[leaf.states], u_b, params)
                if stored is not None:
                    out = stored(t, out)
                if inputs is not None and b in reuse:
                    inputs[b] = (u_b, out)
                if fresh is not None and b in sampled:
                    if isinstance(out, (tuple, list)):        # a block's rows
                        out = stack([row(r, zero) for r in out])
                    out = xp.asarray(out)
                    out = out[:, None] if out.ndim == 1 else out
                    out = xp.broadcast_to(out, (leaf.block.noutputs,) + x.shape[1:])
                    if renew is not None:     # renewed where due, else the held value
                        j = sampled[b]
                        out = xp.where(renew[j], out, held[j])
                    fresh[b] = out
            for k in taken:
                y[b][k] = row(out[k], zero)
        return y, zero

    def output_rows(y, u, zero, rows):
        if not rows:
            return xp.zeros((0,) + zero.shape)
        return stack([row(combine(graph.outputs[r], y, u, zero), zero) for r in rows])

    def derivative(t, x, u, params, held=(), rows=None):
        inputs = {}
        y, zero = signals(t, x, u, params, held, inputs=inputs)
        parts = []                  # the state derivative, row by row, stacked once
        for b in stateful:
            leaf = leaves[b]
            if b in inputs and leaf.derivative_outputs is not None:
                out = inputs[b][1]          # the derivative is among the block's outputs
                parts.extend(row(out[k], zero) for k in leaf.derivative_outputs)
                continue
            u_b = inputs[b][0] if b in inputs else block_inputs(b, y, u, zero)
            dx = leaf.updfcn(t, x[leaf.states], u_b, params)
            if not isinstance(dx, (tuple, list)):
                dx = xp.reshape(dx, (leaf.block.nstates, zero.shape[0]))
            parts.extend(row(dx[k], zero) for k in range(leaf.block.nstates))
        dx = stack(parts) if parts else 0.0 * x
        return dx if rows is None else (dx, output_rows(y, u, zero, rows))

    def outputs(t, x, u, params, rows, held=()):
        y, zero = signals(t, x, u, params, held)
        return output_rows(y, u, zero, rows)

    def sample(t, x, u, params, held=(), renew=None):
        """Outputs of the sampled leaves at ``t``: all afresh, or where ``renew[j]``.

        With ``renew`` (one flag per sampled leaf), a leaf not due keeps its
        held output, and a leaf that is due reads the held outputs of the
        others (a block sampled at another rate holds its value in between).
        """
        if not graph.sampled:
            return ()
        fresh = {}
        signals(t, x, u, params, held, fresh, renew)
        return tuple(fresh[b] for b in graph.sampled)

    return derivative, outputs, sample


def _stored_outputs(xp):
    """``stored(t, out)``: ``out`` passed through a conditional (see :func:`make_functions`)."""
    import jax

    def nan_like(value):
        value = xp.asarray(value)
        return xp.full_like(value, xp.nan) if xp.issubdtype(value.dtype, xp.inexact) else value

    def nan(out):
        return jax.tree_util.tree_map(nan_like, out)

    def stored(t, out):
        return jax.lax.cond(xp.isfinite(t), lambda o: o, nan, out)

    return stored


def rk4_step(derivative, x, t0, h, stage, params, held=(), rows=None):
    """One classical Runge-Kutta step from ``t0`` of length ``h``.

    ``stage`` has shape ``(3, n_inputs, R)``: the external inputs at the
    step's start (right limit), middle and end (left limit); ``held`` the
    held outputs of sampled leaves (constant over the step). With ``rows``,
    returns ``(x_new, outputs at t0)``, the outputs from the first stage's
    evaluation.
    """
    u0, um, u1 = ([row for row in stage[k]] for k in range(3))
    if rows is None:
        k1 = derivative(t0, x, u0, params, held)
    else:
        k1, y0 = derivative(t0, x, u0, params, held, rows)
    k2 = derivative(t0 + h / 2, x + (h / 2) * k1, um, params, held)
    k3 = derivative(t0 + h / 2, x + (h / 2) * k2, um, params, held)
    k4 = derivative(t0 + h, x + h * k3, u1, params, held)
    x_new = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x_new if rows is None else (x_new, y0)


class TimeGrid:
    """Output samples and RK4 sub-steps aligned to breakpoints.

    Parameters
    ----------
    duration, dt, step : float
        Simulated time, output period and largest integration step (s);
        ``dt`` must be a multiple of ``step``.
    breakpoints : iterable of float
        Times where an input jumps or kinks; no step straddles one.

    Attributes
    ----------
    time : numpy.ndarray, shape (n_samples,)
        Output sample times ``0, dt, ...``.
    starts, steps : numpy.ndarray, shape (n_samples - 1, m)
        Start time and length of every sub-step of every output interval.
    """

    def __init__(self, duration, dt, step, breakpoints=()):
        ratio = dt / step
        if abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
            raise ValueError(f"dt ({dt!r} s) must be a multiple of step ({step!r} s)")
        ratio = max(int(round(ratio)), 1)
        n_intervals = int(math.floor(duration / dt + 1e-9))
        if n_intervals < 1:
            raise ValueError(f"duration ({duration!r} s) must be at least dt ({dt!r} s)")
        self.time = np.arange(n_intervals + 1) * dt
        uniform = self.time[:-1, None] + np.arange(ratio + 1)[None, :] * (dt / ratio)
        uniform[:, -1] = self.time[1:]
        inside = {}
        tol = 1e-9 * dt
        for b in sorted({float(b) for b in breakpoints}):
            s = int(math.floor(b / dt))
            if not (0 <= s < n_intervals):
                continue
            if np.min(np.abs(uniform[s] - b)) > tol:
                inside.setdefault(s, []).append(b)
        extra = max((len(v) for v in inside.values()), default=0)
        m = ratio + extra
        edges = np.empty((n_intervals, m + 1))
        edges[:, :ratio + 1] = uniform
        edges[:, ratio + 1:] = uniform[:, -1:]
        for s, points in inside.items():
            row = np.sort(np.concatenate([uniform[s], points]))
            edges[s, :len(row)] = row
            edges[s, len(row):] = row[-1]
        self.starts = edges[:, :-1]
        self.steps = np.diff(edges, axis=1)
        self.ends = edges[:, 1:]

    @property
    def shape(self):
        """``(n_intervals, sub-steps per interval)``."""
        return self.steps.shape

    def stage_times(self):
        """Times of the stage inputs, shape ``(n_intervals, m, 3)``: start, middle, end."""
        return np.stack([self.starts, self.starts + self.steps / 2,
                         np.nextafter(self.ends, -np.inf)], axis=-1)


def sample_flags(grid, periods):
    """Which sub-steps end on a sample instant, per sampled block.

    Parameters
    ----------
    grid : TimeGrid
        Its sub-steps must end on every instant ``k * period`` (pass the
        instants as breakpoints).
    periods : sequence of float
        Sample time (s) of each sampled block.

    Returns
    -------
    numpy.ndarray of bool, shape (n_intervals, m, len(periods))
        ``True`` where a sub-step of non-zero length ends on ``k * period``.
    """
    flags = np.zeros(grid.shape + (len(periods),), dtype=bool)
    tol = 1e-9 * float(grid.time[1] - grid.time[0])
    for j, period in enumerate(periods):
        k = np.round(grid.ends / period)
        flags[..., j] = (np.abs(grid.ends - k * period) <= tol) & (grid.steps > 0) & (k > 0)
    return flags


def sample_instants(duration, periods):
    """Every sample instant ``k * period`` in ``(0, duration)`` of the given periods."""
    out = set()
    for period in periods:
        count = int(math.floor(duration / period + 1e-9))
        out.update(float(k * period) for k in range(1, count + 1) if k * period < duration)
    return out

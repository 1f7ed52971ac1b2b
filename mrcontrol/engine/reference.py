"""The python-control engine: a prepared problem run by :func:`control.input_output_response`.

The reference against which the fixed-step engines are measured. It runs
the one-scenario problem of :func:`mrcontrol.engine.prepare.prepare` with
solver settings that are safe for road inputs: the time window is cut at
every breakpoint of the problem (of its roads, its other inputs and its
blocks, e.g. a fault's start), each smooth piece is integrated on its own by
:func:`scipy.integrate.solve_ivp` with a step limit tied to the inputs'
features, and the pieces are joined on the problem's output grid.
"""

from __future__ import annotations

import math

import control
import numpy as np

from .guards import check_method, check_solve_ivp_options, check_work
from .prepare import sample_road
from .response import diverged

__all__ = ["DEFAULT_SOLVER_OPTIONS", "solver_options", "pieces", "run_reference"]

#: Solver options used unless the caller overrides them.
DEFAULT_SOLVER_OPTIONS = {"method": "RK45", "rtol": 1e-6, "atol": 1e-9}

# Input samples per piece for python-control's piecewise-linear input
# interpolation; far more than the 1 ms output grid needs for a bump.
_MIN_INPUT_SAMPLES = 200


def solver_options(method=None, options=None, nstates=None):
    """:data:`DEFAULT_SOLVER_OPTIONS` with ``options`` merged over them and ``method`` set.

    ``options`` is checked by :func:`~mrcontrol.engine.guards.check_solve_ivp_options`
    (``nstates``: the length of an array tolerance).

    Raises
    ------
    TypeError
        If ``method`` is neither a method name nor an ``OdeSolver`` subclass, or
        ``options`` is not a dict.
    ValueError
        If an option is unknown or out of its range, or the method unknown.
    """
    if method is not None:
        method = check_method(method)
    merged = dict(DEFAULT_SOLVER_OPTIONS)
    if options is not None:
        merged.update(check_solve_ivp_options(options, nstates))
    if method is not None:
        merged["method"] = method
    return merged


def pieces(spec):
    """The ``(start, end)`` times of the pieces integrated one after the other.

    The window from 0 to the last output sample, cut at every breakpoint
    of the problem (``spec["breakpoints"]``).
    """
    end = float(spec["grid"].time[-1])
    edges = sorted({0.0, *(b for b in spec["breakpoints"] if b < end), end})
    return list(zip(edges[:-1], edges[1:]))


def _inputs_at(spec, times):
    """The external inputs at ``times``, ``(n_inputs, n_times)``; checked finite."""
    rows = []
    for label in spec["labels"]:
        source = spec["sources"].get(label, 0.0)
        rows.append(np.full(times.shape, source) if isinstance(source, float)
                    else sample_road(source, times, spec["names"][label]))
    return np.vstack(rows)


def run_reference(spec, method=None, options=None):
    """Run a one-scenario problem with python-control's adaptive solver.

    Parameters
    ----------
    spec : dict
        The prepared problem (:func:`mrcontrol.engine.prepare.prepare`, one
        scenario).
    method : str, optional
        :func:`scipy.integrate.solve_ivp` method; default ``"RK45"``.
    options : dict, optional
        Further solver options, merged over :data:`DEFAULT_SOLVER_OPTIONS`.
        A ``max_step`` given here is still capped by the inputs' own limit
        and by a quarter of each piece.

    Returns
    -------
    y, x : numpy.ndarray
        Outputs ``(n_rows, 1, n_samples)`` and states ``(n_states, 1,
        n_samples)`` on the problem's output grid.
    """
    system = spec["graph"].system
    options = solver_options(method, options)
    user_max_step = float(options.pop("max_step", math.inf))
    t_out = spec["grid"].time
    dt = float(t_out[1])
    step_limit = user_max_step
    for source in spec["sources"].values():
        if not isinstance(source, float):
            step_limit = min(step_limit, dt if source.max_step is None else source.max_step)
    parts = pieces(spec)
    # solve_ivp takes at least four steps per piece, and at least one per max_step
    check_work(sum(max(4, math.ceil((end - start) / step_limit)) for start, end in parts),
               1, system.nstates, caller="simulate (engine 'python-control')",
               hint="a larger solve_ivp_kwargs['max_step'] (a plain-callable road also "
                    "bounds the step by dt: a larger dt) or a shorter duration")
    state = spec["x0"][:, 0]
    params = spec["given_params"]
    y = np.empty((system.noutputs, 1, t_out.size))
    x = np.empty((system.nstates, 1, t_out.size))
    done = 0
    for k, (start, end) in enumerate(parts):
        last = k == len(parts) - 1
        length = end - start
        t_in = np.linspace(start, end, max(_MIN_INPUT_SAMPLES, int(math.ceil(length / dt)) + 1))
        # Sample the inputs just inside the piece, so that a jump at ``end``
        # belongs to the next piece.
        t_sample = t_in.copy()
        t_sample[-1] = np.nextafter(end, start)
        keep = (t_out >= start) & ((t_out <= end) if last else (t_out < end))
        t_eval = np.unique(np.concatenate([t_out[keep], [end]]))
        inputs = _inputs_at(spec, t_sample)
        # a state that overflows ends in solve_ivp's failure, reported as every engine's
        # divergence (the numpy engine's values are checked afterwards, not warned of)
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                response = control.input_output_response(
                    system, t_in, inputs, state, params=params,
                    evaluation_times=t_eval, return_states=True,
                    solve_ivp_kwargs=dict(options, max_step=min(step_limit, length / 4.0)))
        except RuntimeError as error:
            if "solve_ivp failed" not in str(error):
                raise
            raise diverged(system, spec, f" between t = {start:.6g} and {end:.6g} s: "
                                         f"scipy's {error}") from error
        states = np.atleast_2d(response.states)
        state = states[:, -1]
        n_keep = int(keep.sum())
        y[:, 0, done:done + n_keep] = np.atleast_2d(response.outputs)[:, :n_keep]
        x[:, 0, done:done + n_keep] = states[:, :n_keep]
        done += n_keep
    return y[list(spec["rows"])], x if spec["return_x"] else None

"""Time simulation of suspension systems on a road.

:func:`simulate` runs one scenario on one of three engines
(:data:`mrcontrol.engine.ENGINES`):

``"python-control"``
    The reference: :func:`control.input_output_response` with solver
    settings that are safe for road inputs: the time window is cut at every
    breakpoint of the road (the step, the start and end of a bump), each
    smooth piece is integrated on its own with a step limit tied to the
    road's features, and the pieces are joined into one
    :class:`control.TimeResponseData`.
``"numpy"``, ``"jax"``
    Fixed-step RK4 on a grid aligned to the breakpoints, evaluating the
    same block functions in the order read from the interconnect
    (:mod:`mrcontrol.engine`); JAX compiles it.
"""

from __future__ import annotations

import math
import numbers

import control
import numpy as np

from .. import config
from ..roads.profiles import check_road
from .backends import run_jax, run_numpy
from .batch import engine_response
from .graph import system_graph
from .prepare import (
    check_params,
    choose_engine,
    prepare,
    run_problem,
    sampled_inputs,
)

__all__ = ["simulate", "DEFAULT_SOLVER_OPTIONS"]


#: Solver options used unless the caller overrides them.
DEFAULT_SOLVER_OPTIONS = {"method": "RK45", "rtol": 1e-6, "atol": 1e-9}

# Input samples per segment used for the piecewise-linear input interpolation
# of python-control; far more than the 1 ms output grid needs for a bump.
_MIN_INPUT_SAMPLES = 200


def _positive(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return float(value)


def _input_functions(system, road, road_input, inputs):
    labels = list(system.input_labels)
    if road_input not in labels:
        raise ValueError(
            f"road_input: the system has no input {road_input!r}; its inputs are "
            f"{', '.join(labels)}")
    functions = {road_input: road}
    for key, value in (inputs or {}).items():
        if key not in labels:
            raise ValueError(
                f"inputs: the system has no input {key!r}; its inputs are "
                f"{', '.join(labels)}")
        if key == road_input:
            raise ValueError(f"inputs: {key!r} is the road input; pass it as road")
        if callable(value):
            functions[key] = check_road(value, argument=f"inputs[{key!r}]")
        else:
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise ValueError(
                    f"inputs[{key!r}] must be a finite number or a callable of time, "
                    f"got {value!r}")
            functions[key] = float(value)
    return labels, functions


def _sample_inputs(labels, functions, times):
    """Input matrix at ``times``; raises on non-finite road or input values."""
    rows = []
    for label in labels:
        source = functions.get(label, 0.0)
        if isinstance(source, float):
            rows.append(np.full(times.shape, source))
            continue
        values = np.asarray(source(times), dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            raise ValueError(
                f"input {label!r} returned a non-finite value "
                f"({values[bad][0]!r}) at t = {times[bad][0]:.6g} s")
        rows.append(values)
    return np.vstack(rows)


def simulate(system, road, duration, *, engine=None, params=None, dt=1e-3, step=None,
             inputs=None, x0=None, road_input="x_r", solve_ivp_method=None,
             solve_ivp_kwargs=None):
    """Simulate a system driven by a road profile.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        Any python-control system with an input named ``road_input``: the
        plant, a closed loop, a linear :class:`control.StateSpace`.
    road : Road or callable
        Road profile ``road(t)`` in m, e.g. :func:`mrcontrol.step` or
        :func:`mrcontrol.bump`. Its breakpoints cut the integration.
    duration : float
        Simulated time (s), > 0. The simulation starts at ``t = 0``.
    engine : {None, "python-control", "numpy", "jax"}, optional
        ``None`` (default) picks the fastest engine that runs the system: JAX
        where it is installed and every block is written for any array
        namespace, else numpy; with solver options it is the
        ``"python-control"`` engine, the adaptive reference path. The
        response records the engine (``response.engine``).
    params : dict, optional
        python-control parameters keyed ``<block>_<name>`` (e.g.
        ``{"plant_c_s": 1500.0}``); an unknown key is an error that lists
        the valid ones.
    dt : float, optional
        Output sample period (s), default 1 ms. Outputs are returned at
        ``0, dt, 2 dt, ...`` up to ``duration`` (from the solver's dense
        output). It also bounds the solver's step for inputs whose features
        are unknown (plain callables).
    step : float, optional
        Integration step (s) of the fixed-step engines; by default 1 ms
        (``mrcontrol.config.defaults["engine.step"]``), or the finer step a block declares, shortened
        where needed to divide ``dt``.
    inputs : dict, optional
        Values of the system's other inputs, by name: a number (constant) or
        a callable of time. Inputs not named here are zero.
    x0 : array_like, optional
        Initial state; zero (rest at static equilibrium) by default.
    road_input : str, optional
        Name of the road input, default ``"x_r"``.
    solve_ivp_method : str, optional
        Integration method of :func:`scipy.integrate.solve_ivp` (python-control
        engine); default ``"RK45"``. Use ``"LSODA"`` or ``"Radau"`` for stiff
        systems.
    solve_ivp_kwargs : dict, optional
        Further solver options (python-control engine), merged over
        :data:`DEFAULT_SOLVER_OPTIONS`. A ``max_step`` given here is still
        capped by the road's own limit.

    Returns
    -------
    control.TimeResponseData
        Outputs, states and inputs addressable by name, e.g.
        ``response.outputs["a_p"]``.

    Raises
    ------
    ValueError
        If ``duration`` or ``dt`` is not positive and finite, an input or
        parameter name is unknown, the engine is unknown or cannot run the
        system, the results would not fit in memory, the road or an input is
        not finite, or the response is not finite (the message names the
        first non-finite signal and its time).
    TypeError
        If ``system`` is not a python-control I/O system or ``road`` is not
        callable.

    Examples
    --------
    >>> import mrcontrol
    >>> resp = mrcontrol.simulate(mrcontrol.quarter_car(), mrcontrol.step(0.1, 0.5), 4.0)
    >>> resp.outputs["x_p"].shape
    (4001,)
    """
    graph = system_graph(system)
    solver_options = solve_ivp_method is not None or solve_ivp_kwargs is not None
    if solver_options and engine is None:
        engine = "python-control"       # solver options only mean something there
    if solver_options and engine != "python-control":
        raise ValueError(f"solve_ivp_method and solve_ivp_kwargs apply to the python-control "
                         f"engine only; the {engine!r} engine takes step=")
    if engine != "python-control":
        if isinstance(road, (list, tuple)):
            raise TypeError("road must be one road; use mrcontrol.simulate_batch for several")
        spec = prepare(system, road, duration, params=params, inputs=inputs, x0=x0,
                       road_input=road_input, dt=dt, step=step, return_x=True, engine=engine)
        run = run_jax if spec["engine"] == "jax" else run_numpy
        y, x = run_problem(spec, run)
        return engine_response(system, spec, y, x, multi_trace=False,
                               inputs=sampled_inputs(spec))
    choose_engine(engine, graph)
    road = check_road(road)
    duration = _positive(duration, "duration")
    dt = _positive(dt, "dt")
    if dt > duration:
        raise ValueError(f"dt must be <= duration ({duration!r} s), got {dt!r}")
    samples = math.floor(duration / dt + 1e-9) + 1
    if 8 * samples * (system.noutputs + system.nstates + system.ninputs) > config.defaults["engine.max_result_bytes"]:
        raise ValueError(f"duration / dt gives {samples} samples, whose results would not fit "
                         "in memory; choose a larger dt or a shorter duration")
    check_params(graph, params)
    labels, functions = _input_functions(system, road, road_input, inputs)

    options = dict(DEFAULT_SOLVER_OPTIONS)
    options.update(solve_ivp_kwargs or {})
    if solve_ivp_method is not None:
        options["method"] = solve_ivp_method
    user_max_step = float(options.pop("max_step", math.inf))

    n_out = int(math.floor(duration / dt + 1e-9)) + 1
    t_out = np.arange(n_out) * dt
    cuts = set()
    step_limit = user_max_step
    for source in functions.values():
        if isinstance(source, float):
            continue
        cuts.update(b for b in source.breakpoints if 0.0 < b < duration)
        step_limit = min(step_limit, dt if source.max_step is None else source.max_step)
    edges = np.array(sorted({0.0, *cuts, float(t_out[-1])}))

    state = np.zeros(system.nstates) if x0 is None else np.asarray(x0, dtype=float)
    if state.shape != (system.nstates,) or not np.all(np.isfinite(state)):
        raise ValueError(
            f"x0 must be a finite array of shape ({system.nstates},), got {x0!r}")

    pieces_t, pieces_y, pieces_x, pieces_u = [], [], [], []
    for k, (start, end) in enumerate(zip(edges[:-1], edges[1:])):
        last = k == len(edges) - 2
        length = end - start
        n_in = max(_MIN_INPUT_SAMPLES, int(math.ceil(length / dt)) + 1)
        t_in = np.linspace(start, end, n_in)
        # Sample the inputs just inside the piece, so that a jump at ``end``
        # belongs to the next piece.
        t_sample = t_in.copy()
        t_sample[-1] = np.nextafter(end, start)
        u_in = _sample_inputs(labels, functions, t_sample)
        keep = (t_out >= start) & ((t_out <= end) if last else (t_out < end))
        t_eval = np.unique(np.concatenate([t_out[keep], [end]]))
        response = control.input_output_response(
            system, t_in, u_in, state, params=params, evaluation_times=t_eval,
            return_states=True,
            solve_ivp_kwargs=dict(options, max_step=min(step_limit, length / 4.0)))
        states = np.atleast_2d(response.states)
        state = states[:, -1]
        n_keep = int(keep.sum())
        pieces_t.append(response.time[:n_keep])
        pieces_y.append(np.atleast_2d(response.outputs)[:, :n_keep])
        pieces_x.append(states[:, :n_keep])
        pieces_u.append(np.atleast_2d(response.inputs)[:, :n_keep])

    time = np.concatenate(pieces_t)
    outputs = np.concatenate(pieces_y, axis=1)
    states = np.concatenate(pieces_x, axis=1)
    inputs_out = np.concatenate(pieces_u, axis=1)
    bad = ~np.isfinite(outputs)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(
            f"the response of {system.name!r} is not finite: output "
            f"{system.output_labels[row]!r} at t = {time[col]:.6g} s")
    return control.TimeResponseData(
        time, outputs, states, inputs_out,
        output_labels=system.output_labels, state_labels=system.state_labels,
        input_labels=system.input_labels, sysname=system.name,
        title=f"Road response of {system.name}", return_x=True, params=params)

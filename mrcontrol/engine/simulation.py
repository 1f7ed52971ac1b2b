"""Time simulation of suspension systems on a road.

:func:`simulate` runs one scenario on one of three engines
(:data:`mrcontrol.engine.ENGINES`), all from the same prepared problem
(:func:`mrcontrol.engine.prepare.prepare`: the same checks, breakpoints and
parameters) and into the same response (:mod:`.response`):

``"python-control"``
    The reference (:mod:`.reference`): :func:`control.input_output_response`
    on each smooth piece between the problem's breakpoints (of the road, the
    other inputs and the blocks, e.g. a fault's start), with a step limit
    tied to the road's features, the pieces joined on the output grid.
``"numpy"``, ``"jax"``
    Fixed-step RK4 (or another scheme, ``solver=``) on a grid aligned to
    the same breakpoints, evaluating the same block functions in the order
    read from the interconnect (:mod:`mrcontrol.engine`); JAX compiles it.
"""

from __future__ import annotations

from .backends import run_jax, run_numpy
from .prepare import engine_name, prepare, run_problem, sampled_inputs
from .reference import DEFAULT_SOLVER_OPTIONS, run_reference, solver_options
from .response import engine_response

__all__ = ["simulate", "DEFAULT_SOLVER_OPTIONS"]


def simulate(system, road, duration, *, engine=None, params=None, dt=1e-3, step=None,
             inputs=None, x0=None, road_input="x_r", solve_ivp_method=None,
             solve_ivp_kwargs=None, solver=None):
    """Simulate a system driven by a road profile.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        Any python-control system with an input named ``road_input``: the
        plant, a closed loop, a linear :class:`control.StateSpace`.
    road : Road or callable
        Road profile ``road(t)`` in m, e.g. :func:`mrcontrol.step` or
        :func:`mrcontrol.bump`. Its breakpoints, and those of the other
        inputs and of the blocks (a fault's start), cut the integration on
        every engine. One road: for several, use
        :func:`mrcontrol.simulate_batch`.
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
        the valid ones. One value per key: an array of several values is an
        error (one value per scenario is :func:`mrcontrol.simulate_batch`'s
        job); an array of one value counts as that value. The response
        records them (``response.params``).
    dt : float, optional
        Output sample period (s), default 1 ms. Outputs are returned at
        ``0, dt, 2 dt, ...`` up to ``duration`` (from the solver's dense
        output). It also bounds the solver's step for inputs whose features
        are unknown (plain callables).
    step : float, optional
        Integration step (s) of the fixed-step engines; by default 1 ms
        (``mrcontrol.config.defaults["engine.step"]``), or the finer step a
        block declares, shortened where needed to divide ``dt``. The
        python-control engine chooses its own steps and refuses ``step``.
    inputs : dict, optional
        Values of the system's other inputs, by name: a number (constant) or
        a callable of time. Inputs not named here are zero.
    x0 : array_like, optional
        Initial state; zero (rest at static equilibrium) by default.
    road_input : str, optional
        Name of the road input, default ``"x_r"``.
    solve_ivp_method : str or scipy.integrate.OdeSolver subclass, optional
        Integration method of :func:`scipy.integrate.solve_ivp` (python-control
        engine); default ``"RK45"``. Use ``"LSODA"`` or ``"Radau"`` for stiff
        systems.
    solve_ivp_kwargs : dict, optional
        Further solver options (python-control engine), merged over
        :data:`DEFAULT_SOLVER_OPTIONS`: ``method``, ``rtol`` (finite, >=
        100 machine epsilons), ``atol`` (finite, > 0; a number or one value
        per state), ``first_step`` and ``max_step`` (finite, > 0); another
        key is an error. A ``max_step`` given here is still capped by the
        road's own limit.
    solver : str or ButcherTableau, optional
        Fixed-step scheme of the numpy and JAX engines: ``"rk4"``,
        ``"bosh3"``, ``"heun"`` (:data:`mrcontrol.engine.solvers.SOLVERS`) or
        a :class:`~mrcontrol.engine.solvers.ButcherTableau`; by default
        ``mrcontrol.config.defaults["engine.solver"]`` (``"rk4"``). The
        python-control engine refuses any other than the default.

    Returns
    -------
    control.TimeResponseData
        Outputs, states and inputs addressable by name, e.g.
        ``response.outputs["a_p"]``.

    Raises
    ------
    ValueError
        If ``duration`` or ``dt`` is not positive and finite, an input or
        parameter name is unknown, a parameter holds several values, the
        engine is unknown or cannot run the system, solver options are given
        to a fixed-step engine or ``step`` to the python-control engine,
        a solver option is unknown or out of range, the results would not
        fit in memory, the work would exceed
        ``mrcontrol.config.defaults["engine.max_work"]``
        (:func:`mrcontrol.engine.check_work`), the road or an input is not
        finite, or the response diverged (the message, the same on every
        engine, names the first non-finite signal and its time, or on the
        python-control engine the piece where its solver failed).
    TypeError
        If ``system`` is not a python-control I/O system, ``road`` is not
        callable (or is a list of roads), or an input is an array or a list.

    Examples
    --------
    >>> import mrcontrol
    >>> resp = mrcontrol.simulate(mrcontrol.quarter_car(), mrcontrol.step(0.1, 0.5), 4.0)
    >>> resp.outputs["x_p"].shape
    (4001,)
    """
    engine = engine_name(engine)
    uses_solver = solve_ivp_method is not None or solve_ivp_kwargs is not None
    if uses_solver and engine is None:
        engine = "python-control"       # solver options only mean something there
    if uses_solver and engine != "python-control":
        raise ValueError(f"solve_ivp_method and solve_ivp_kwargs apply to the python-control "
                         f"engine only; the {engine!r} engine takes step=")
    if engine == "python-control":
        solver_options(solve_ivp_method, solve_ivp_kwargs,          # checked before anything
                       getattr(system, "nstates", None))
        if step is not None:
            raise ValueError("step applies to the fixed-step engines ('numpy', 'jax'); the "
                             "python-control engine chooses its own steps: bound them with "
                             "solve_ivp_kwargs={'max_step': ...}")
    spec = prepare(system, road, duration, params=params, inputs=inputs, x0=x0,
                   road_input=road_input, dt=dt, step=step, return_x=True, engine=engine,
                   single=True, solver=solver)
    if spec["engine"] == "python-control":
        y, x = run_reference(spec, solve_ivp_method, solve_ivp_kwargs)
    else:
        y, x = run_problem(spec, run_jax if spec["engine"] == "jax" else run_numpy)
    return engine_response(system, spec, y, x, multi_trace=False,
                           inputs=sampled_inputs(spec))

"""Many scenarios at once: :func:`simulate_batch` on the numpy or JAX engine.

One call simulates ``N`` scenarios of the same system -- one road for all or
one road each, any block parameter as a scalar or as one value per scenario
-- and returns a multi-trace :class:`control.TimeResponseData` (one trace per
scenario) that :func:`mrcontrol.rms`, :func:`mrcontrol.peak` and the plots
accept.
"""

from __future__ import annotations

import control

from .backends import run_jax, run_numpy
from .prepare import prepare, run_problem
from .response import engine_response

__all__ = ["simulate_batch"]


def _check_system(system, road_input):
    if not isinstance(road_input, str):
        raise TypeError(f"road_input must be the name (str) of the system's road input, got "
                        f"{type(road_input).__name__}")
    controller_like = isinstance(system, control.NonlinearIOSystem) and \
        road_input not in system.input_labels and \
        set(system.output_labels) <= {"F_desired", "i_cmd"}
    if system is None or controller_like or not isinstance(system, control.NonlinearIOSystem):
        raise TypeError(
            "system must be a python-control system with a road input, e.g. "
            "mrcontrol.closed_loop(controller) (mrcontrol.closed_loop(None) for the passive "
            f"car); got {type(system).__name__}. Since mrcontrol 0.2 simulate_batch takes the "
            "system, not the controller")


def simulate_batch(system, roads, duration, *, params=None, engine=None, outputs=None,
                   dt=1e-3, step=None, n=None, inputs=None, x0=None, road_input="x_r",
                   return_states=False, solver=None):
    """Simulate ``N`` scenarios of one system at once, with fixed-step RK4 (or ``solver``).

    Parameters
    ----------
    system : control.NonlinearIOSystem
        Any system with a road input: :func:`mrcontrol.closed_loop`, a
        plant, or an interconnect of your own.
    roads : Road, callable or list of them
        One road for every scenario, or one road per scenario.
    duration : float
        Simulated time (s), > 0.
    params : dict, optional
        python-control parameters keyed ``<block>_<name>`` (``plant_m_s``,
        ``controller_c_sky``): numbers, or arrays of one value per scenario.
        An unknown key is an error that lists the valid ones; values are
        checked by the same rule as the block's constructor.
    engine : {None, "numpy", "jax"}, optional
        ``None`` picks JAX where it is installed and every block can run on
        it, else numpy. The response records it (``response.engine``).
    outputs : sequence of str, optional
        Outputs to record; all by default. Fewer outputs and a larger ``dt``
        keep large batches in memory.
    dt : float, optional
        Output sample period (s), a multiple of ``step``; default 1 ms.
    step : float, optional
        Integration step (s); by default 1 ms (``mrcontrol.config.defaults["engine.step"]``),
        or the finer step a block declares, shortened where needed to divide
        ``dt``; steps are cut at every road breakpoint.
    n : int, optional
        Number of scenarios when nothing else sets it (one road, scalar
        parameters); default 1.
    inputs : dict, optional
        Other inputs of the system by name: a number or a road.
    x0 : array_like, optional
        Initial state, shape ``(n_states,)`` or ``(n_states, N)``; zero by
        default.
    road_input : str, optional
        Name of the road input, default ``"x_r"``.
    return_states : bool, optional
        Also return the states.
    solver : str or ButcherTableau, optional
        Fixed-step scheme: ``"rk4"``, ``"bosh3"``, ``"heun"``
        (:data:`mrcontrol.engine.solvers.SOLVERS`) or a
        :class:`~mrcontrol.engine.solvers.ButcherTableau`; by default
        ``mrcontrol.config.defaults["engine.solver"]`` (``"rk4"``).

    Returns
    -------
    control.TimeResponseData
        Multi-trace: ``outputs`` of shape ``(n_outputs, N, n_samples)``,
        samples at ``0, dt, ...``; ``rms(response, "a_p")`` gives ``N``
        values.

    Raises
    ------
    ValueError
        Raised before any simulation for an unknown engine, solver or parameter key,
        an out-of-range value, mismatched per-scenario lengths, ``n < 1``,
        an empty road list, results that would not fit in memory or work
        above ``mrcontrol.config.defaults["engine.max_work"]``
        (:func:`mrcontrol.engine.check_work`); after
        it, if the response is not finite (the message names the signal,
        scenario and time).
    TypeError
        If ``system`` is not a python-control system, ``n`` is not an
        integer, or a road is not callable.

    Examples
    --------
    >>> import numpy as np, mrcontrol
    >>> loop = mrcontrol.closed_loop(mrcontrol.skyhook())
    >>> batch = mrcontrol.simulate_batch(
    ...     loop, mrcontrol.paper_step(), 1.0, engine="numpy",
    ...     params={"controller_c_sky": np.array([1000.0, 3000.0])})
    >>> mrcontrol.rms(batch, "a_p").shape
    (2,)
    """
    _check_system(system, road_input)
    spec = prepare(system, roads, duration, n=n, params=params, inputs=inputs, x0=x0,
                   road_input=road_input, outputs=outputs, dt=dt, step=step,
                   return_x=return_states, engine=engine, solver=solver)
    if spec["engine"] == "python-control":
        raise ValueError("simulate_batch runs on the 'numpy' or 'jax' engine; use "
                         "mrcontrol.simulate(..., engine='python-control') per scenario")
    run = run_jax if spec["engine"] == "jax" else run_numpy
    y, x = run_problem(spec, run)
    return engine_response(system, spec, y, x, multi_trace=True)

"""Checks that refuse a simulation before it runs: its work, and the solver options it is given.

:func:`check_work` bounds what a simulation would cost -- integration steps
x scenarios x states, and the memory of its step grid -- before anything is
allocated, on every engine; the frequency responses and the studies call it
for their own sweeps. :func:`check_solve_ivp_options` checks the options
passed to :func:`scipy.integrate.solve_ivp` through the python-control
engine (known keys, finite tolerances, a valid method, positive steps), which
scipy itself would only warn about or would loop on without end.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .. import config
from ..blocks.checks import positive, real_array

__all__ = ["check_work", "check_solve_ivp_options", "check_method", "SOLVE_IVP_KEYS",
           "SOLVE_IVP_METHODS"]

#: The :func:`scipy.integrate.solve_ivp` options the python-control engine passes on.
SOLVE_IVP_KEYS = ("method", "rtol", "atol", "first_step", "max_step")

#: The method names of :func:`scipy.integrate.solve_ivp`.
SOLVE_IVP_METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")

# scipy raises a relative tolerance below 100 machine epsilons to that floor, with a warning.
_RTOL_FLOOR = 100 * np.finfo(float).eps


def _count(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def _size(value):
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if value < 1024 or unit == "TiB":
            return f"{value:.3g} {unit}"
        value /= 1024
    return f"{value:.3g} TiB"      # pragma: no cover


def check_work(steps, scenarios=1, states=1, *, step_bytes=0, caller="the simulation",
               hint="a larger step, a shorter duration or fewer scenarios"):
    """Refuse a simulation that would cost too much, before anything is allocated.

    The work is ``steps * scenarios * max(states, 1)`` state updates, at most
    ``mrcontrol.config.defaults["engine.max_work"]`` (``1e11`` by default:
    minutes on the JAX engine for a large batch, hours in a Python loop);
    the memory of the step grid is ``steps * step_bytes``, at most
    ``mrcontrol.config.defaults["engine.max_result_bytes"]`` (4 GiB).

    Parameters
    ----------
    steps : float
        Integration steps of one scenario (at least as many as the solver
        takes), >= 0.
    scenarios : float, optional
        Scenarios integrated (a batch, the frequencies of a sweep), >= 0.
    states : float, optional
        States of the system (a system without states counts as one).
    step_bytes : float, optional
        Bytes allocated per step (the time grid and the sampled inputs);
        0 where nothing is allocated per step.
    caller : str, optional
        What would run, for the message (e.g. ``"frequency_response"``).
    hint : str, optional
        How to make it cheaper, for the message ("choose ...").

    Returns
    -------
    float
        The work, in state updates.

    Raises
    ------
    ValueError
        If the work or the memory is above its limit; the message gives the
        number of steps, the work, the bytes and the limit's configuration
        key (``mrcontrol.config.set_defaults("engine", max_work=...)``).

    Examples
    --------
    >>> from mrcontrol.engine import check_work
    >>> check_work(4000, scenarios=100, states=6)
    2400000.0
    """
    steps, scenarios = _count(steps, "steps"), _count(scenarios, "scenarios")
    states, step_bytes = max(_count(states, "states"), 1.0), _count(step_bytes, "step_bytes")
    work = steps * scenarios * states
    limit = config.defaults["engine.max_work"]
    cost = (f"{caller} would take {steps:,.0f} integration step(s) x {scenarios:,.0f} "
            f"scenario(s) x {states:,.0f} state(s) = {work:.3g} state updates")
    if work > limit:
        raise ValueError(
            f"{cost}, more than the limit of {limit:.3g} "
            "(mrcontrol.config.defaults['engine.max_work']); choose " + hint +
            ", or raise the limit with mrcontrol.config.set_defaults('engine', max_work=...)")
    need, memory = steps * step_bytes, config.defaults["engine.max_result_bytes"]
    if need > memory:
        raise ValueError(
            f"{cost} and allocate {_size(need)} for its step grid ({steps:,.0f} steps x "
            f"{step_bytes:.0f} bytes), more than the limit of {_size(memory)} "
            "(mrcontrol.config.defaults['engine.max_result_bytes']); choose " + hint +
            ", or raise the limit with "
            "mrcontrol.config.set_defaults('engine', max_result_bytes=...)")
    return work


def _tolerance(value, name, nstates):
    arr = real_array(value, name, low=0.0, low_open=True)
    if arr.ndim > 1 or (arr.ndim == 1 and nstates is not None and arr.size != nstates):
        raise ValueError(f"{name} must be a number > 0 or one value per state "
                         f"({nstates} values), got shape {arr.shape}")
    return float(arr) if arr.ndim == 0 else arr


def check_solve_ivp_options(options, nstates=None, argument="solve_ivp_kwargs"):
    """Checked :func:`scipy.integrate.solve_ivp` options of the python-control engine.

    Parameters
    ----------
    options : dict
        Keys among :data:`SOLVE_IVP_KEYS`: ``method`` (a name of
        :data:`SOLVE_IVP_METHODS` or a :class:`scipy.integrate.OdeSolver`
        subclass), ``rtol`` (>= 100 machine epsilons, about 2.2e-14, the
        floor scipy would raise it to) and ``atol`` (> 0), each finite, a
        number or one value per state, ``first_step`` and ``max_step``
        (finite, > 0).
    nstates : int, optional
        States of the system, the length of an array tolerance.
    argument : str, optional
        The argument's name, for the messages.

    Returns
    -------
    dict
        The options, tolerances as floats or arrays, steps as floats.

    Raises
    ------
    ValueError
        For an unknown key (the message lists the known ones), a tolerance
        that is not finite and positive, an unknown method or a step that is
        not finite and positive.
    TypeError
        If ``options`` is not a dict, or ``method`` neither a name nor an
        ``OdeSolver`` subclass.
    """
    if not isinstance(options, dict):
        raise TypeError(f"{argument} must be a dict of scipy.integrate.solve_ivp options "
                        f"({', '.join(SOLVE_IVP_KEYS)}), got {type(options).__name__}")
    unknown = [k for k in options if k not in SOLVE_IVP_KEYS]
    if unknown:
        raise ValueError(f"{argument}: unknown option(s) {', '.join(map(repr, unknown))}; the "
                         f"python-control engine takes {', '.join(SOLVE_IVP_KEYS)}")
    checked = {}
    for key, value in options.items():
        name = f"{argument}[{key!r}]"
        if key == "method":
            checked[key] = check_method(value, name)
        elif key in ("rtol", "atol"):
            checked[key] = _tolerance(value, name, nstates)
        else:
            checked[key] = positive(value, name)
    rtol = np.asarray(checked.get("rtol", 1.0))
    if np.any(rtol < _RTOL_FLOOR):
        raise ValueError(f"{argument}['rtol'] must be >= {_RTOL_FLOOR:.3g} (100 machine "
                         f"epsilons, scipy's floor), got {options['rtol']!r}")
    return checked


def check_method(method, argument="solve_ivp_method"):
    """A :func:`scipy.integrate.solve_ivp` method: a name or an ``OdeSolver`` subclass."""
    from scipy.integrate import OdeSolver

    if isinstance(method, type) and issubclass(method, OdeSolver):
        return method
    if not isinstance(method, str):
        raise TypeError(f"{argument} must be the name of a scipy.integrate.solve_ivp method "
                        f"({', '.join(map(repr, SOLVE_IVP_METHODS))}) or a "
                        f"scipy.integrate.OdeSolver subclass, got {method!r}")
    if method not in SOLVE_IVP_METHODS:
        raise ValueError(f"{argument} must be one of {', '.join(map(repr, SOLVE_IVP_METHODS))} "
                         f"or a scipy.integrate.OdeSolver subclass, got {method!r}")
    return method

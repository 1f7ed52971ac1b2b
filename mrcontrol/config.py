"""Defaults of the toolbox, in one place, in the manner of :mod:`control.config`.

:data:`defaults` holds the settings a user may want to change for a session,
keyed ``"<module>.<name>"``; :func:`set_defaults` changes them with the same
checks as the functions that read them, and :func:`reset_defaults` restores
them. The environment variable ``MRCONTROL_JAX_WORKERS`` (a positive
integer) sets the JAX engine's worker threads where
``defaults["engine.jax_workers"]`` is ``None``; it is read here and nowhere
else.

Examples
--------
>>> import mrcontrol
>>> mrcontrol.config.set_defaults("engine", step=5e-4)
>>> mrcontrol.config.defaults["engine.step"]
0.0005
>>> mrcontrol.config.reset_defaults()
"""

from __future__ import annotations

import math
import numbers
import os

__all__ = ["defaults", "set_defaults", "reset_defaults", "jax_workers", "WORKERS_VARIABLE",
           "SOLVER_NAMES"]

#: Environment variable that sets the JAX engine's worker threads (a positive integer).
WORKERS_VARIABLE = "MRCONTROL_JAX_WORKERS"

_INITIAL = {
    # integration step (s) of the fixed-step engines when no block asks for less
    "engine.step": 1e-3,
    # largest result (outputs and states) one simulation may allocate, in bytes;
    # also the limit of its step grid (mrcontrol.engine.check_work)
    "engine.max_result_bytes": 4 * 2**30,
    # most work one simulation may take: integration steps x scenarios x states
    # (mrcontrol.engine.check_work); 1e11 is minutes for a large JAX batch
    "engine.max_work": 1e11,
    # threads that run the JAX engine's chunks: None for $MRCONTROL_JAX_WORKERS or the cores
    "engine.jax_workers": None,
    # most scenarios in one chunk of the JAX engine
    "engine.jax_chunk": 1024,
    # fixed-step scheme of the numpy and JAX engines: a name of
    # mrcontrol.engine.solvers.SOLVERS or a ButcherTableau
    "engine.solver": "rk4",
}

#: Names of the schemes in :data:`mrcontrol.engine.solvers.SOLVERS` (this layer
#: sits below the engine, so it keeps their names to check a default).
SOLVER_NAMES = ("rk4", "bosh3", "heun", "ros3")

#: The current defaults, ``{"<module>.<name>": value}``; change them with :func:`set_defaults`.
defaults = dict(_INITIAL)


def _positive_real(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _positive_integer(value, name):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def _solver(value):
    if isinstance(value, str):
        if value not in SOLVER_NAMES:
            raise ValueError(f"solver must be one of {', '.join(map(repr, SOLVER_NAMES))} "
                             f"or a ButcherTableau, got {value!r}")
        return value
    if type(value).__name__ != "ButcherTableau" or not hasattr(value, "nodes"):
        raise TypeError(f"solver must be a solver name ({', '.join(map(repr, SOLVER_NAMES))}) "
                        f"or a mrcontrol.engine.solvers.ButcherTableau, got {value!r}")
    return value


_CHECKS = {
    "engine.step": lambda v: _positive_real(v, "step"),
    "engine.max_result_bytes": lambda v: _positive_integer(v, "max_result_bytes"),
    "engine.max_work": lambda v: _positive_real(v, "max_work"),
    "engine.jax_workers": lambda v: None if v is None else _positive_integer(v, "jax_workers"),
    "engine.jax_chunk": lambda v: _positive_integer(v, "jax_chunk"),
    "engine.solver": _solver,
}


def set_defaults(module, **keywords):
    """Set defaults of one module, as :func:`control.set_defaults` does.

    Parameters
    ----------
    module : str
        The module the defaults belong to, e.g. ``"engine"``.
    **keywords
        ``name=value`` for each default ``"<module>.<name>"`` to set.

    Raises
    ------
    ValueError
        If ``module`` has no defaults, a name is unknown (the message lists
        the known ones) or a value is out of its range.
    """
    known = sorted({key.partition(".")[0] for key in _INITIAL})
    if not isinstance(module, str) or module not in known:
        raise ValueError(f"module must be one of {', '.join(map(repr, known))}, got {module!r}")
    checked = {}
    for name, value in keywords.items():
        key = f"{module}.{name}"
        if key not in _INITIAL:
            names = [k.partition(".")[2] for k in _INITIAL if k.startswith(module + ".")]
            raise ValueError(f"unknown default {name!r} of {module!r}; its defaults are "
                             f"{', '.join(names)}")
        checked[key] = _CHECKS[key](value)
    defaults.update(checked)


def reset_defaults():
    """Restore every default to its initial value."""
    defaults.clear()
    defaults.update(_INITIAL)


def jax_workers():
    """Threads that run the JAX engine's chunks.

    ``defaults["engine.jax_workers"]`` where set, else
    ``$MRCONTROL_JAX_WORKERS``, else the cores this process may use.

    Raises
    ------
    ValueError
        If the environment variable is set to anything but a positive integer.
    """
    if defaults["engine.jax_workers"] is not None:
        return defaults["engine.jax_workers"]
    value = os.environ.get(WORKERS_VARIABLE)
    if value is not None and value.strip():
        if not value.strip().isdigit() or int(value) < 1:
            raise ValueError(f"{WORKERS_VARIABLE} must be a positive integer (threads), "
                             f"got {value!r}")
        return int(value)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                               # not on Linux
        return max(1, os.cpu_count() or 1)

"""The response of any engine: one :class:`control.TimeResponseData` from a prepared problem.

Every engine (numpy, JAX, python-control) returns its outputs and states as
arrays of shape ``(n_rows, N, n_samples)`` on the prepared problem's output
grid; :func:`engine_response` checks them for non-finite values and wraps
them, recording the engine (``response.engine``) and the parameters given
(``response.params``).
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["engine_response", "diverged"]


def diverged(system, spec, detail):
    """The one error of every engine for a response that diverged: a ``ValueError``.

    ``detail`` says where (``": output(s) 'x_p' not finite at t = 0.1 s"``);
    the message names the system and the engine and how to proceed.
    """
    hint = "tighten solve_ivp_kwargs" if spec["engine"] == "python-control" \
        else "reduce step"
    return ValueError(
        f"the response of {system.name!r} diverged{detail} (simulated with engine "
        f"{spec['engine']!r}); check the parameters and inputs, or {hint}")


def engine_response(system, spec, y, x, *, multi_trace, inputs=None):
    """A :class:`control.TimeResponseData` from an engine run.

    Parameters
    ----------
    system : control.InputOutputSystem
        The simulated system (its signal labels and name).
    spec : dict
        The prepared problem (:func:`mrcontrol.engine.prepare.prepare`).
    y, x : numpy.ndarray
        Outputs ``(n_rows, N, n_samples)`` and states ``(n_states, N,
        n_samples)`` (or ``None``).
    multi_trace : bool
        One trace per scenario (:func:`mrcontrol.simulate_batch`), or the
        single scenario's arrays without the scenario axis.
    inputs : numpy.ndarray, optional
        External inputs at the output samples, ``(n_inputs, n_samples)``.

    Raises
    ------
    ValueError
        If an output is not finite; the message names the signal(s), the
        scenario (for a batch), the time and the engine.
    """
    labels = [system.output_labels[r] for r in spec["rows"]]
    time = spec["grid"].time
    # a sum is finite when every value is (one pass, no mask of the whole
    # result); only where it is not (or overflows) are the values searched
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.sum(y)
    if not np.isfinite(total) and (bad := ~np.isfinite(y)).any():
        col = int(np.argmax(bad.any(axis=(0, 1))))          # the earliest time
        rows_bad, traces = np.nonzero(bad[:, :, col])
        where = f" in scenario {traces[0]}" if multi_trace else ""
        names = ", ".join(repr(labels[r]) for r in sorted(set(rows_bad)))
        raise diverged(system, spec, f"{where}: output(s) {names} not finite at "
                                     f"t = {time[col]:.6g} s")
    if not multi_trace:
        y, x = y[:, 0], (None if x is None else x[:, 0])
    # python-control's constructor copies its arrays (np.array); the engine's
    # are fresh and the caller's alone, so the response is checked and built
    # on the first sample and then given the whole arrays (no copy of a large
    # batch, and no second copy in memory)
    first = (slice(None),) * (y.ndim - 1) + (slice(0, 1),)
    response = control.TimeResponseData(
        time[:1], y[first], None if x is None else x[first],
        None if inputs is None else inputs[..., :1], output_labels=labels,
        input_labels=list(system.input_labels) if inputs is not None else None,
        state_labels=system.state_labels if x is not None else None, sysname=system.name,
        title=f"Road response of {system.name} (engine: {spec['engine']})",
        return_x=x is not None, multi_trace=multi_trace, issiso=False,
        trace_labels=[f"scenario {k}" for k in range(y.shape[1])] if multi_trace else None,
        params=dict(spec.get("given_params", {})))
    response.t, response.y, response.x, response.u = time, y, x, inputs
    response.engine = spec["engine"]
    return response

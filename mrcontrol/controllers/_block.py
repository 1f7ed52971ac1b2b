"""Shared construction of controller blocks (private)."""

from __future__ import annotations

import math
import numbers

import control
import numpy as np

__all__ = ["static_controller", "check_value"]


def check_value(value, name, *, low=None, high=None, low_open=False):
    """Return ``value`` as a float after range checks; errors name ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (value < low or (low_open and value == low)):
        bound = f"> {low}" if low_open else f">= {low}"
        raise ValueError(f"{name} must be {bound}, got {value!r}")
    if high is not None and value > high:
        raise ValueError(f"{name} must be <= {high}, got {value!r}")
    return value


def static_controller(law, inputs, output, params, name, doc_name):
    """A static controller block.

    ``law(signals, p)`` gets a dict of input arrays by name and a dict of
    parameter values by their short names, and returns the output array. The
    block's python-control parameters are ``{name}_{short}``, so they never
    collide inside ``interconnect``, and may be overridden per simulation
    (or set to arrays, one value per batch column).
    """
    inputs = list(inputs)
    keys = {short: f"{name}_{short}" for short in params}
    block_params = {keys[short]: value for short, value in params.items()}

    def outfcn(t, x, u, p):
        u = np.asarray(u, dtype=float)
        signals = {label: u[k] for k, label in enumerate(inputs)}
        values = {short: p.get(key, block_params[key]) for short, key in keys.items()}
        out = law(signals, values)
        batch = u.shape[1:] if u.ndim > 1 else ()
        return np.broadcast_to(np.asarray(out, dtype=float), batch).reshape(1, *batch)

    sys = control.nlsys(None, outfcn, inputs=inputs, outputs=[output], name=name,
                        params=block_params)
    sys.law_name = doc_name
    return sys

"""Argument checks shared by the damper modules (private)."""

import numpy as np

__all__ = ["positive_scalar", "not_nan", "check_block_signals"]


def positive_scalar(value, name):
    """Return ``value`` as a float, or raise if it is not finite and > 0."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(out) or out <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return out


def not_nan(value, name):
    """Return ``value`` as a float array, or raise ``ValueError`` on NaN."""
    arr = np.asarray(value, dtype=float)
    if np.isnan(arr).any():
        raise ValueError(f"{name} must not be NaN")
    return arr


def check_block_signals(block, labels, u):
    """Raise a clear ``ValueError`` if a block input is NaN.

    python-control reports a NaN inside ``interconnect`` as an "algebraic
    loop"; naming the signal is more useful.
    """
    u = np.asarray(u, dtype=float)
    if np.isnan(u).any():
        bad = [labels[k] for k in range(len(labels)) if np.isnan(u[k]).any()]
        raise ValueError(f"input {bad[0]!r} of block {block!r} is NaN")
    return u

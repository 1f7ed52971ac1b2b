"""Signal checks shared by the damper modules (private)."""

import numbers

import numpy as np

from ..blocks.checks import real_array
from ..blocks.declaration import is_numpy, namespace

__all__ = ["not_nan", "check_block_signals"]


def not_nan(value, name):
    """Return ``value`` as a float array of finite values, or raise naming ``name``."""
    return real_array(value, name)


def check_block_signals(block, labels, u, t=None, *, allow=(), hint=""):
    """Raise a clear ``ValueError`` if a block input is NaN (numpy only).

    python-control reports a NaN inside ``interconnect`` as an "algebraic
    loop"; naming the signal and the time is more useful. Inputs named in
    ``allow`` are not checked (a block that passes an invalid value on, for
    a fail-safe downstream); ``hint`` ends the message. Under a compiled
    engine (JAX) values cannot raise; the engines check the response after
    the run.
    """
    xp = namespace(u)
    if not is_numpy(xp):
        return u
    u = np.asarray(u, dtype=float)
    checked = [k for k, label in enumerate(labels) if label not in allow]
    bad = [labels[k] for k in checked if np.isnan(u[k]).any()]
    if bad:
        when = f" at t = {float(t):.6g} s" if isinstance(t, numbers.Real) else ""
        raise ValueError(f"input {bad[0]!r} of block {block!r} is NaN{when}{hint}")
    return u

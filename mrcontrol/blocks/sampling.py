"""Sampled blocks: outputs held between sample instants (zero-order hold).

An ECU runs its control law at a fixed rate and holds each command until the
next sample; :func:`sampled` marks a block to behave so on the fixed-step
engines. At every instant ``k * sample_time`` (``k = 0, 1, ...``) the block's
outputs are computed from the signals at that instant and held until the
next; states the block may have (a filter of its own) integrate
continuously. :func:`mrcontrol.closed_loop` with ``sample_time=`` samples the
ECU's blocks: the controller, the inverse damper model and the fail-safe
supervisor (the current driver, the damper, faults and the plant stay
continuous).

The sample instants are integration breakpoints, so the hold is exact on the
engine's grid. Between samples a held block is not evaluated at all, which
is where the speed comes from: a fuzzy controller sampled at 1 kHz is
evaluated once per millisecond instead of at every Runge-Kutta stage.

python-control's adaptive solver has no zero-order hold for a continuous
system, so ``engine="python-control"`` refuses a sampled system; the numpy
and JAX engines agree with each other, and the sampled loop converges to
the continuous one as the sample time shrinks (both tested).
"""

from __future__ import annotations

import copy

import control

from .checks import at_most, positive
from .declaration import SAMPLE_TIME_ATTRIBUTE, sample_time

__all__ = ["sampled", "sample_time"]

#: Longest sample time accepted (s): slower than this is not a control loop.
MAX_SAMPLE_TIME = 1.0


def sampled(block, sample_time):
    """A copy of a block whose outputs are held between samples (zero-order hold).

    Parameters
    ----------
    block : control.NonlinearIOSystem
        One block (not an interconnect): a controller, say.
    sample_time : float
        Sample time in s, in (0, 1]; e.g. ``1e-3`` for a 1 kHz ECU.

    Returns
    -------
    control.NonlinearIOSystem
        The same block (same name, signals, parameters and functions) marked
        as sampled; ``block`` itself is unchanged. Use it in an interconnect
        that runs on ``engine="numpy"`` or ``"jax"``.

    Raises
    ------
    TypeError
        If ``block`` is not a python-control I/O system, or is an
        interconnect (sample its blocks instead).
    ValueError
        If ``sample_time`` is not in (0, 1] s.

    Examples
    --------
    >>> import mrcontrol
    >>> ecu = mrcontrol.sampled(mrcontrol.skyhook(2500.0), 1e-3)
    >>> mrcontrol.blocks.sample_time(ecu), mrcontrol.blocks.sample_time(mrcontrol.skyhook(2500.0))
    (0.001, None)
    """
    if not isinstance(block, control.NonlinearIOSystem):
        raise TypeError("block must be a python-control I/O system (a NonlinearIOSystem), "
                        f"got {type(block).__name__}")
    if isinstance(block, control.InterconnectedSystem):
        raise TypeError(f"block {block.name!r} is an interconnect; sample its blocks "
                        "(e.g. closed_loop(..., sample_time=...)), not the whole system")
    period = at_most(positive(sample_time, "sample_time"), MAX_SAMPLE_TIME, "sample_time")
    out = copy.copy(block)
    setattr(out, SAMPLE_TIME_ATTRIBUTE, period)
    return out

"""Fail-safe supervision of the current command: no NaN or infinity reaches the driver.

:func:`failsafe` returns a block with site ``"command"``: it sits between
the controller (or the inverse damper model) and the current driver, reads
the command ``i_cmd`` and passes on a command that is always finite and
within ``[0, i_max]``, with a flag ``failsafe_active``.
"""

from __future__ import annotations

from functools import partial

from ..blocks.checks import block_name, positive, real
from .fault_blocks import fault_block, rebuilder

__all__ = ["DEFAULT_GRACE_TIME", "DEFAULT_SAFE_CURRENT", "failsafe"]

#: Default grace time (s): how long the last valid command is held. 50 ms
#: bridges a few lost samples of a 1 kHz controller or a short sensor glitch
#: yet is a small part of the body bounce period (0.6 s at 1.67 Hz).
DEFAULT_GRACE_TIME = 0.05

#: Default safe current (A), a medium current; see :func:`failsafe`.
DEFAULT_SAFE_CURRENT = 0.5

#: Time constant (s) of the tracking filter of the held command and of the
#: reset of the invalid-time timer: 1 ms, as fast as the loop's other filters.
TIME_CONSTANT = 1e-3


def failsafe(grace_time=DEFAULT_GRACE_TIME, safe_current=DEFAULT_SAFE_CURRENT, i_max=2.0, *,
             time_constant=TIME_CONSTANT, name="failsafe"):
    """Fail-safe current command: hold the last valid command, then a fixed safe current.

    Policy:

    1. While the command ``i_cmd`` is finite it is passed through, saturated
       into ``[0, i_max]``, and ``failsafe_active`` is 0.
    2. When it is NaN or infinite, the block outputs the last valid
       (saturated) command for ``grace_time`` seconds, then the fixed
       ``safe_current``, until the command is finite again; meanwhile
       ``failsafe_active`` is 1. A finite command is passed through again at
       once.
    3. No NaN or infinity ever reaches the block's outputs or state
       derivatives: an invalid command is replaced by a selection
       (``where``), never used in arithmetic.

    As a continuous-time block it has two states. ``i_held`` (A) tracks the
    saturated valid command through a first-order filter of time constant
    ``time_constant`` (1 ms) and is frozen while the command is invalid, so
    the held value is the command as it was about 1 ms before it became
    invalid. ``t_invalid`` (s) grows at rate 1 while the command is invalid
    and decays to 0 with the same time constant while it is valid: a valid
    stretch of a few milliseconds resets it, while a command that flickers
    invalid with valid gaps well under 1 ms accumulates its invalid time
    (the valid samples in between are still passed through).

    Safe current: 0.5 A by default, measured on the paper's car with the
    corrected Choi damper at a constant current (``mr_quarter_car``, 4 s,
    python-control reference path), against the passive car (``c_s`` only):

    ============  =======================  ==========================
    current       paper step: RMS a_p,     paper bump: RMS a_p,
                  travel, tyre force       travel, tyre force
    ============  =======================  ==========================
    passive       4.02, 22.9 mm, 1741 N    4.32, 23.1 mm, 1408 N
    0 A           3.18, 14.3 mm, 1345 N    3.87, 15.6 mm, 1173 N
    0.25 A        3.06, 12.5 mm, 1297 N    3.91, 14.4 mm, 1168 N
    0.5 A         3.05, 11.3 mm, 1283 N    4.03, 13.8 mm, 1197 N
    1 A           3.15, 10.0 mm, 1294 N    4.39, 13.1 mm, 1304 N
    2 A           3.65,  8.7 mm, 1402 N    5.34, 12.9 mm, 1592 N
    paper fuzzy   2.79, 15.0 mm, 1346 N    3.30, 15.5 mm,  981 N
    ============  =======================  ==========================

    (a_p in m/s^2; the last row, the paper's fuzzy controller, for
    reference.) At 0.5 A all three figures are below the passive car's on
    both roads (seat acceleration -24 % and -7 %, travel -50 % and -41 %,
    tyre force -26 % and -15 %), seat acceleration and tyre force are within
    4 % of the best constant current on either road, and travel is 12-21 %
    below the 0 A (field-off) car's, leaving margin to the bump stops. From
    1 A on the bump's seat acceleration exceeds the passive car's.

    Parameters
    ----------
    grace_time : float, optional
        How long the last valid command is held (s), >= 0 (parameter
        ``grace_time``); default 0.05 s. 0 goes to the safe current at once.
    safe_current : float, optional
        Current commanded after the grace time (A), in ``[0, i_max]``
        (parameter ``safe_current``); default 0.5 A.
    i_max : float, optional
        Largest current (A), > 0; default 2 A (the Choi damper's).
    time_constant : float, optional
        Time constant (s) of the held command's tracking filter and of the
        timer's reset, > 0; default 1 ms. Keep it above ``dt / 2.7`` for a
        fixed-step RK4 integrator of step ``dt``.
    name : str, optional
        Block name, default ``"failsafe"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"command"``. Input ``i_cmd`` (A); outputs ``i_cmd`` (A, in
        ``[0, i_max]``) and ``failsafe_active`` (1 while the command is not
        passed through, else 0), both depending directly on the input.
        States ``i_held`` (A) and ``t_invalid`` (s), both 0 from rest (start
        ``i_held`` at the initial command otherwise). Parameters
        ``<name>_grace_time`` and ``<name>_safe_current``.
        ``block.breakpoints == ()``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range (``safe_current`` above ``i_max``
        included).

    Examples
    --------
    >>> import numpy as np
    >>> from mrcontrol.loop.safety import failsafe
    >>> fs = failsafe()
    >>> fs.outfcn(0.0, np.array([0.8, 0.01]), np.array([np.nan]), {})  # holding
    array([0.8, 1. ])
    >>> fs.outfcn(0.0, np.array([0.8, 0.2]), np.array([np.inf]), {})   # safe
    array([0.5, 1. ])
    """
    i_max = positive(i_max, "i_max")
    grace_time = real(grace_time, "grace_time", low=0.0)
    safe_current = real(safe_current, "safe_current", low=0.0, high=i_max)
    tau = positive(time_constant, "time_constant")
    name = block_name(name, "name")
    return fault_block(
        "failsafe", name, "command", partial(_supervised, i_max), inputs=["i_cmd"],
        outputs=["i_cmd", "failsafe_active"],
        feedthrough={"i_cmd": ("i_cmd",), "failsafe_active": ("i_cmd",)},
        update=partial(_supervisor_rates, i_max, tau), states=["i_held", "t_invalid"],
        params={"grace_time": grace_time, "safe_current": safe_current},
        ranges={"grace_time": {"low": 0.0}, "safe_current": {"low": 0.0, "high": i_max}},
        constants=(i_max, tau),
        rebuild=rebuilder(failsafe, grace_time, safe_current, i_max, time_constant=tau))


# Module-level functions bound with partial (not closures): the block pickles.

def _command(xp, u, i_max):
    """(valid, saturated command with invalid values replaced by 0)."""
    valid = xp.isfinite(u[0])
    return valid, xp.clip(xp.where(valid, u[0], 0.0), 0.0, i_max)


def _supervisor_rates(i_max, tau, xp, t, x, u, p):
    valid, sat = _command(xp, u, i_max)
    held = xp.where(valid, (sat - x[0]) / tau, xp.zeros_like(x[0]))
    timer = xp.where(valid, -x[1] / tau, xp.ones_like(x[1]))
    return xp.stack(xp.broadcast_arrays(held, timer))


def _supervised(i_max, xp, t, x, u, p):
    valid, sat = _command(xp, u, i_max)
    fallback = xp.where(x[1] < p["grace_time"], xp.clip(x[0], 0.0, i_max),
                        p["safe_current"])
    current = xp.where(valid, sat, fallback)
    flag = xp.where(valid, 0.0, 1.0)
    return xp.stack(xp.broadcast_arrays(current, flag))

"""Fault blocks: sensor and current-path faults that slot into a closed loop.

Each function returns a python-control block (:func:`mrcontrol.blocks.make_block`)
whose :class:`~mrcontrol.blocks.BlockInfo` ``site`` says where it goes:

``"sensor"``
    Input and output are one measured signal under the same name (e.g.
    ``a_s``), between the measurement and the controller's input of that
    name: :func:`sensor_noise`, :func:`sensor_bias`, :func:`sensor_drift`,
    :func:`sensor_dropout`, :func:`sensor_delay`.
``"current"``
    Input and output ``i`` (A), between the current driver's output and the
    damper's current input: :func:`driver_stuck`, :func:`slow_coil`,
    :func:`mr_effect_lost`.

Conventions:

* A fault switching on at ``t_start`` (and off at ``t_start + duration``) is
  active on ``[t_start, t_start + duration)``, with an exact switch; its
  switch times are ``block.breakpoints``, where a simulator cuts its
  integration so that no step straddles a discontinuity. At a breakpoint
  itself the block gives its after-switch value.
* Fault magnitudes (offset, rate, RMS, delay, current, time constant) are
  python-control parameters keyed ``<block name>_<short name>`` (e.g.
  ``bias_a_s_offset``), changeable per simulation or per scenario; switch
  times, seeds, modes and orders are constants listed in the block's ``key``.
* The block functions are written once over the array namespace of their
  arguments and broadcast over a trailing batch axis (numpy, ``jax.jit``).
* Zero initial states mean the signal was 0 before ``t = 0`` (rest).
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np

from ..blocks.checks import block_name, choice, integer, positive, real
from .fault_blocks import (
    active,
    delay_realisation,
    duration_or_inf,
    rebuilder,
    signal_block,
    start_time,
)

__all__ = [
    "HOLD_TIME_CONSTANT",
    "sensor_noise",
    "sensor_bias",
    "sensor_drift",
    "sensor_dropout",
    "sensor_delay",
    "driver_stuck",
    "slow_coil",
    "mr_effect_lost",
]

#: Time constant (s) of the filter through which a "hold" dropout's state
#: tracks its healthy input: fast against the wheel hop (12 Hz), no faster
#: than the loop's own filters (1 ms branch, 1.6 ms sensor), so it adds no
#: stiffness; RK4 is stable with it for steps up to 2.7 ms.
HOLD_TIME_CONSTANT = 1e-3

#: Methods of :func:`sensor_delay`.
DELAY_METHODS = ("lags", "pade")

_MAX_DELAY_ORDER = 10


def _additive(kind, signal, name, term, *, params, ranges, constants=(), breakpoints=(),
              rebuild=None):
    """Sensor block ``y = u + term(xp, t, p)`` (bias, drift, noise)."""
    return signal_block(kind, name, "sensor", signal, partial(_plus_term, term),
                        params=params, ranges=ranges,
                        constants=constants, breakpoints=breakpoints, rebuild=rebuild)


def sensor_noise(signal, rms, bandwidth=100.0, seed=0, *, components=32, name=None):
    """Seeded measurement noise: ``y = u + n(t)``, a sum of sinusoids.

    ``n(t) = rms * sqrt(2 / M) * sum_k sin(2 pi f_k t + phi_k)``, ``f_k``
    uniform in ``((k - 1) B / M, k B / M]`` (a flat spectrum up to the
    bandwidth ``B``), ``phi_k`` uniform in ``[0, 2 pi)``, both from
    ``numpy.random.default_rng(seed)``. A fixed function of time: the same on
    every engine and at every step size. Its mean square tends to ``rms**2``
    over long windows; over ``T`` seconds it deviates by averages of
    ``cos(W t + phi)`` for the sums and differences ``W`` of the ``2 pi f_k``,
    each at most ``2 / (|W| T)`` (about 0.6 % on the RMS over 4 s at
    100 Hz with 32 components).

    Parameters
    ----------
    signal : str
        Measured signal (input and output name).
    rms : float
        RMS of the noise, in the signal's unit, >= 0 (parameter ``rms``).
    bandwidth : float, optional
        Highest noise frequency ``B`` (Hz), in (0, 1e6]; default 100 Hz.
        Keep it well below the Nyquist frequency of a fixed-step integrator
        (500 Hz at the default 1 ms step), which samples the noise at its stages.
    seed : int, optional
        Seed of the frequencies and phases, >= 0; default 0.
    components : int, optional
        Number of sinusoids ``M``, 1 to 1024; default 32.
    name : str, optional
        Block name, default ``f"noise_{signal}"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"sensor"``, static, output depends on its input; parameter
        ``<name>_rms``; ``block.breakpoints == ()``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range.
    """
    name = f"noise_{block_name(signal, 'signal')}" if name is None else name
    rms = real(rms, "rms", low=0.0)
    bandwidth = real(bandwidth, "bandwidth", low=0.0, high=1e6, low_open=True)
    seed = integer(seed, "seed", low=0)
    components = integer(components, "components", low=1, high=1024)
    rng = np.random.default_rng(seed)
    strata = np.arange(components) + (1.0 - rng.uniform(size=components))
    omega = 2.0 * np.pi * bandwidth * strata / components
    phase = rng.uniform(0.0, 2.0 * np.pi, size=components)
    amplitude = math.sqrt(2.0 / components)
    term = partial(_noise_term, omega, phase, amplitude)
    return _additive("sensor_noise", signal, name, term, params={"rms": rms},
                     ranges={"rms": {"low": 0.0}},
                     constants=(tuple(omega.tolist()), tuple(phase.tolist())),
                     rebuild=rebuilder(sensor_noise, signal, rms, bandwidth, seed,
                                       components=components))


def sensor_bias(signal, offset, *, name=None):
    """A constant sensor offset: ``y = u + offset``.

    Parameters
    ----------
    signal : str
        Measured signal (input and output name).
    offset : float
        Offset in the signal's unit, any finite value (parameter ``offset``).
    name : str, optional
        Block name, default ``f"bias_{signal}"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"sensor"``, static, output depends on its input; parameter
        ``<name>_offset``; ``block.breakpoints == ()``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If ``offset`` is not finite or a name is not an identifier.
    """
    name = f"bias_{block_name(signal, 'signal')}" if name is None else name
    offset = real(offset, "offset")
    return _additive("sensor_bias", signal, name, _bias_term, params={"offset": offset},
                     ranges={"offset": {}}, rebuild=rebuilder(sensor_bias, signal, offset))


def sensor_drift(signal, rate, t_start=0.0, *, name=None):
    """A sensor drifting linearly from ``t_start``: ``y = u + rate * max(t - t_start, 0)``.

    Parameters
    ----------
    signal : str
        Measured signal (input and output name).
    rate : float
        Drift rate in the signal's unit per second, any finite value
        (parameter ``rate``).
    t_start : float, optional
        Time the drift starts (s), >= 0; default 0.
    name : str, optional
        Block name, default ``f"drift_{signal}"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"sensor"``, static, output depends on its input; parameter
        ``<name>_rate``; ``block.breakpoints == (t_start,)`` (a kink).

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range.
    """
    name = f"drift_{block_name(signal, 'signal')}" if name is None else name
    rate = real(rate, "rate")
    t_start = start_time(t_start)
    return _additive("sensor_drift", signal, name, partial(_drift_term, t_start),
                     params={"rate": rate},
                     ranges={"rate": {}}, constants=(t_start,), breakpoints=(t_start,),
                     rebuild=rebuilder(sensor_drift, signal, rate, t_start))


def sensor_dropout(signal, t_start, duration=math.inf, mode="nan", *,
                   hold_time_constant=HOLD_TIME_CONSTANT, name=None):
    """A sensor that drops out on ``[t_start, t_start + duration)``.

    ``mode="nan"``: NaN during the dropout (a dead sensor; the controller
    downstream needs :func:`mrcontrol.failsafe`). ``mode="hold"``:
    the last healthy value (a frozen sensor): a state ``held`` tracks the
    input, ``held' = (u - held) / hold_time_constant``, while healthy and is
    frozen (``held' = 0``) during the dropout; the output is ``u`` while
    healthy and ``held``, the input about ``hold_time_constant`` before
    ``t_start``, during the dropout.

    Parameters
    ----------
    signal : str
        Measured signal (input and output name).
    t_start : float
        Start of the dropout (s), >= 0.
    duration : float, optional
        Length of the dropout (s), > 0; default ``inf`` (never recovers).
    mode : {"nan", "hold"}, optional
        Output during the dropout; default ``"nan"``.
    hold_time_constant : float, optional
        Time constant (s) of the tracking filter of ``"hold"``, > 0; default
        :data:`HOLD_TIME_CONSTANT` (1 ms). Keep it below about 2.7 steps of a
        fixed-step RK4 integrator.
    name : str, optional
        Block name, default ``f"dropout_{signal}"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"sensor"``; output depends on its input; ``"hold"``: one state
        ``held``; no parameters; ``block.breakpoints`` is ``(t_start,)`` or
        ``(t_start, t_start + duration)``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range or ``mode`` is unknown.
    """
    name = f"dropout_{block_name(signal, 'signal')}" if name is None else name
    t_start = start_time(t_start)
    duration = duration_or_inf(duration)
    mode = choice(mode, "mode", ("nan", "hold"))
    tau = positive(hold_time_constant, "hold_time_constant")
    t_end = t_start + duration
    breakpoints = (t_start,) if math.isinf(t_end) else (t_start, t_end)
    common = dict(constants=(t_start, t_end, mode, tau), breakpoints=breakpoints,
                  rebuild=rebuilder(sensor_dropout, signal, t_start, duration, mode,
                                    hold_time_constant=tau))
    if mode == "nan":
        return signal_block("sensor_dropout", name, "sensor", signal,
                            partial(_dead, t_start, t_end), **common)
    return signal_block("sensor_dropout", name, "sensor", signal,
                        partial(_held, t_start, t_end),
                        update=partial(_hold_rate, t_start, t_end, tau), states=["held"],
                        **common)


def sensor_delay(signal, delay, order=4, method="lags", *, name=None):
    """A measurement delay ``T``, as a linear state-space block.

    A realisation ``(A1, B1, C1, D1)`` of a 1 s delay, scaled in time:
    ``z' = (A1 z + B1 u) / T``, ``y = C1 z + D1 u`` (``T`` is a parameter).
    ``method="lags"`` (default): ``n = order`` equal first-order lags,
    ``1 / (1 + s T / n)**n``; no feedthrough, a monotone step response (the
    Erlang distribution ``1 - exp(-n t / T) sum_{k<n} (n t / T)**k / k!``).
    ``method="pade"``: the ``[n/n]`` Padé approximant (:func:`control.pade`),
    all-pass, with feedthrough ``D1 = (-1)**n``: its step response jumps to
    ``D1`` first (``n = 1``: ``1 - 2 exp(-2 t / T)``). For fixed-step RK4 keep
    the fastest pole, ``n / T`` (lags) or about ``1.8 n / T`` (Padé), below
    ``2.7 / dt``.

    Parameters
    ----------
    signal : str
        Measured signal (input and output name).
    delay : float
        Delay ``T`` (s), > 0 (parameter ``delay``).
    order : int, optional
        Number of states, 1 to 10; default 4.
    method : {"lags", "pade"}, optional
        Approximation; default ``"lags"``.
    name : str, optional
        Block name, default ``f"delay_{signal}"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"sensor"``; states ``z0`` ... ``z{order-1}`` (for lags, the
        signal after each lag); output depends on its input for Padé only;
        parameter ``<name>_delay``; ``block.breakpoints == ()``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range or ``method`` is unknown.
    """
    name = f"delay_{block_name(signal, 'signal')}" if name is None else name
    delay = positive(delay, "delay")
    order = integer(order, "order", low=1, high=_MAX_DELAY_ORDER)
    method = choice(method, "method", DELAY_METHODS)
    a, b, c, d = delay_realisation(order, method)
    output = partial(_delay_output, c, d) if d else partial(_delay_lagged, c)
    return signal_block(
        "sensor_delay", name, "sensor", signal, output, update=partial(_delay_rate, a, b),
        states=[f"z{k}" for k in range(order)], params={"delay": delay},
        ranges={"delay": {"low": 0.0, "low_open": True}},
        feedthrough=d != 0.0, constants=(order, method),
        rebuild=rebuilder(sensor_delay, signal, delay, order, method))


def _current_override(kind, name, t_start, value, ranges, rebuild):
    """``i = value`` (0 A if ``None``) from ``t_start`` on, the driver's ``i`` before."""
    t_start = start_time(t_start)
    params = {} if value is None else {"current": value}
    output = partial(_overridden, t_start, value is None)
    return signal_block(kind, name, "current", "i", output, params=params, ranges=ranges,
                        constants=(t_start,), breakpoints=(t_start,), rebuild=rebuild)


def driver_stuck(current, t_start=0.0, *, i_max=2.0, name="driver_stuck"):
    """A current driver stuck at a fixed current on ``[t_start, inf)``.

    Parameters
    ----------
    current : float
        The stuck current (A), in ``[0, i_max]`` (parameter ``current``):
        e.g. 0 (open driver) or ``i_max`` (shorted driver).
    t_start : float, optional
        Time the driver sticks (s), >= 0; default 0 (from the start).
    i_max : float, optional
        Largest coil current (A), > 0; default 2 A. Bounds ``current``.
    name : str, optional
        Block name, default ``"driver_stuck"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"current"``, input and output ``i`` (A), static, output
        depends on its input (before ``t_start``); parameter
        ``<name>_current``; ``block.breakpoints == (t_start,)``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If an argument is out of its range.
    """
    i_max = positive(i_max, "i_max")
    current = real(current, "current", low=0.0, high=i_max)
    return _current_override("driver_stuck", name, t_start, current,
                             {"current": {"low": 0.0, "high": i_max}},
                             rebuilder(driver_stuck, current, t_start, i_max=i_max))


def mr_effect_lost(t_start=0.0, *, name="mr_effect_lost"):
    """A damper that loses its MR effect from ``t_start`` on (field-off force only).

    The damper sees 0 A on ``[t_start, inf)``, so it gives its zero-field
    force (a broken coil wire, a demagnetised or sedimented fluid).

    Parameters
    ----------
    t_start : float, optional
        Time the effect is lost (s), >= 0; default 0.
    name : str, optional
        Block name, default ``"mr_effect_lost"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"current"``, input and output ``i`` (A), static, output
        depends on its input (before ``t_start``); no parameters;
        ``block.breakpoints == (t_start,)``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If ``t_start`` is negative or not finite.
    """
    return _current_override("mr_effect_lost", name, t_start, None, {},
                             rebuilder(mr_effect_lost, t_start))


def slow_coil(time_constant, *, name="slow_coil"):
    """A slow coil: the damper's current lags the driver's through a first-order lag.

    ``i' = (i_driver - i) / time_constant``; the damper sees ``i``.

    Parameters
    ----------
    time_constant : float
        Time constant (s), > 0 (parameter ``time_constant``); e.g. 0.02 to
        0.1 s for a degraded coil. Keep it above ``dt / 2.7`` for a
        fixed-step RK4 integrator.
    name : str, optional
        Block name, default ``"slow_coil"``.

    Returns
    -------
    control.NonlinearIOSystem
        Site ``"current"``, input and output ``i`` (A); one state ``i``
        (A, start it at the initial current, 0 from rest); output depends on
        the state only; parameter ``<name>_time_constant``;
        ``block.breakpoints == ()``.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If ``time_constant`` is not finite and > 0.
    """
    time_constant = positive(time_constant, "time_constant")
    return signal_block("slow_coil", name, "current", "i", _coil_current, update=_coil_rate,
                        states=["i"], params={"time_constant": time_constant},
                        ranges={"time_constant": {"low": 0.0, "low_open": True}},
                        feedthrough=False, rebuild=rebuilder(slow_coil, time_constant))


# The blocks' functions ``f(xp, t, x, u, p)``: module-level functions bound with
# partial, not closures, so that a fault block (and a loop holding it) pickles.

def _plus_term(term, xp, t, x, u, p):
    return u + term(xp, t, p)


def _noise_term(omega, phase, amplitude, xp, t, p):
    waves = xp.sin(xp.asarray(omega) * xp.asarray(t) + xp.asarray(phase))
    return p["rms"] * (amplitude * xp.sum(waves))


def _bias_term(xp, t, p):
    return p["offset"]


def _drift_term(t_start, xp, t, p):
    return p["rate"] * xp.maximum(xp.asarray(t) - t_start, 0.0)


def _dead(t_start, t_end, xp, t, x, u, p):
    return xp.where(active(xp, t, t_start, t_end), xp.nan, u)


def _hold_rate(t_start, t_end, tau, xp, t, x, u, p):
    return xp.where(active(xp, t, t_start, t_end), xp.zeros_like(x), (u - x) / tau)


def _held(t_start, t_end, xp, t, x, u, p):
    return xp.where(active(xp, t, t_start, t_end), x, u)


def _delay_rate(a, b, xp, t, x, u, p):
    return (xp.asarray(a) @ x + xp.asarray(b) @ u) / p["delay"]


def _delay_output(c, d, xp, t, x, u, p):
    return xp.asarray(c) @ x + d * u


def _delay_lagged(c, xp, t, x, u, p):
    return xp.asarray(c) @ x


def _overridden(t_start, to_zero, xp, t, x, u, p):
    forced = 0.0 if to_zero else p["current"]
    return xp.where(active(xp, t, t_start), forced, u)


def _coil_rate(xp, t, x, u, p):
    return (u - x) / p["time_constant"]


def _coil_current(xp, t, x, u, p):
    return x + 0.0

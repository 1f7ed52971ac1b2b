"""Fault blocks (mrcontrol.loop.faults) and the fail-safe command block (mrcontrol.failsafe).

Each block is checked on its own: its functions called directly with numpy
1-D and batched 2-D arrays and under ``jax.jit`` (float64 through
``jax.enable_x64``), its values against closed forms, its feedthrough
declaration against what its output actually depends on, and its
:class:`~mrcontrol.blocks.BlockInfo`. Only ``test_failsafe_in_a_quarter_car``
wires a loop, by hand, from the plant, damper and driver blocks.
"""

import math
import re

import control
import numpy as np
import pytest

from mrcontrol.blocks import block_info
from mrcontrol.blocks.checks import real_array
from mrcontrol.loop import faults
from mrcontrol.loop.safety import TIME_CONSTANT, failsafe  # not the package attribute

# One factory per block variant; times chosen so that t = 0.5 s is healthy
# and t = 1.5 s is inside the fault for every switched block.
FACTORIES = {
    "noise": lambda: faults.sensor_noise("a_s", 0.3, bandwidth=50.0, seed=3),
    "bias": lambda: faults.sensor_bias("a_s", 0.7),
    "drift": lambda: faults.sensor_drift("x_s", 0.01, t_start=1.0),
    "dropout_nan": lambda: faults.sensor_dropout("a_s", 1.0, 2.0, "nan"),
    "dropout_hold": lambda: faults.sensor_dropout("a_s", 1.0, 2.0, "hold"),
    "delay_lags": lambda: faults.sensor_delay("v_rel", 0.01, order=3),
    "delay_pade": lambda: faults.sensor_delay("v_rel", 0.01, order=2, method="pade"),
    "stuck": lambda: faults.driver_stuck(2.0, t_start=1.0),
    "slow_coil": lambda: faults.slow_coil(0.05),
    "mr_lost": lambda: faults.mr_effect_lost(t_start=1.0),
    "failsafe": lambda: failsafe(),
}
SITES = {"noise": "sensor", "bias": "sensor", "drift": "sensor", "dropout_nan": "sensor",
         "dropout_hold": "sensor", "delay_lags": "sensor", "delay_pade": "sensor",
         "stuck": "current", "slow_coil": "current", "mr_lost": "current",
         "failsafe": "command"}
TIMES = (0.0, 0.5, 1.0, 1.5, 3.5)


def _evaluate(block, t, x, u, params=None):
    """(state derivative or None, output) from the block's own functions."""
    params = {} if params is None else params
    dx = block.updfcn(t, x, u, params) if block.nstates else None
    return dx, block.outfcn(t, x, u, params)


def _batch(block, n=5, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.1, 1.0, (block.nstates, n)),
            rng.uniform(-0.5, 2.5, (block.ninputs, n)))


@pytest.mark.parametrize("kind", sorted(FACTORIES))
def test_block_info_and_rebuild(kind):
    block = FACTORIES[kind]()
    info = block_info(block)
    assert info.site == SITES[kind] and info.array_api
    hash(info.key)
    assert sorted(info.param_ranges) == sorted(block.params)
    for key, value in block.params.items():
        assert key.startswith(block.name + "_")
        real_array(value, key, **info.param_ranges[key])      # default within its range
    assert set(info.feedthrough) == set(block.output_labels)
    assert isinstance(block.breakpoints, tuple)
    other = info.rebuild("other")
    assert other.name == "other"
    assert sorted(other.params) == sorted(k.replace(block.name, "other", 1)
                                          for k in block.params)
    assert block_info(other).key == info.key and other.breakpoints == block.breakpoints
    assert block_info(other).feedthrough == info.feedthrough


@pytest.mark.parametrize("kind", sorted(FACTORIES))
def test_batch_columns_equal_single_calls(kind):
    block = FACTORIES[kind]()
    x, u = _batch(block)
    for t in TIMES:
        dx, y = _evaluate(block, t, x, u)
        assert y.shape == (block.noutputs, x.shape[1])
        for k in range(x.shape[1]):
            dxk, yk = _evaluate(block, t, x[:, k], u[:, k])
            assert yk.shape == (block.noutputs,)
            # Equal up to the rounding of a matrix product (delay blocks).
            np.testing.assert_allclose(yk, y[:, k], rtol=1e-14, atol=0)
            if dx is not None:
                assert dx.shape == x.shape and dxk.shape == (block.nstates,)
                np.testing.assert_allclose(dxk, dx[:, k], rtol=1e-14, atol=0)


@pytest.mark.parametrize("kind", sorted(FACTORIES))
def test_jit_matches_numpy(kind):
    jax = pytest.importorskip("jax")
    block = FACTORIES[kind]()
    x, u = _batch(block)
    with jax.enable_x64(True):
        import jax.numpy as jnp

        run = jax.jit(lambda t, x, u, p: _evaluate(block, t, x, u, p))
        for t in TIMES:
            for xs, us in ((x, u), (x[:, 0], u[:, 0])):
                dx, y = _evaluate(block, t, xs, us)
                dxj, yj = run(jnp.asarray(t), jnp.asarray(xs), jnp.asarray(us), {})
                assert yj.dtype == jnp.float64
                np.testing.assert_allclose(np.asarray(yj), y, rtol=1e-12, atol=1e-12)
                if dx is not None:
                    np.testing.assert_allclose(np.asarray(dxj), dx, rtol=1e-12, atol=1e-12)
        if block.params:                 # per-scenario parameters as traced arrays
            key = sorted(block.params)[0]
            values = np.linspace(0.5, 1.0, x.shape[1]) * block.params[key]
            _, y = _evaluate(block, 1.5, x, u, {key: values})
            _, yj = run(1.5, jnp.asarray(x), jnp.asarray(u), {key: jnp.asarray(values)})
            np.testing.assert_allclose(np.asarray(yj), y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("kind", sorted(FACTORIES))
def test_feedthrough_declaration_matches_dependence(kind):
    block = FACTORIES[kind]()
    info = block_info(block)
    x, u = _batch(block, n=1)
    x, u = x[:, 0], u[:, 0]
    for j, output in enumerate(block.output_labels):
        declared = set(info.feedthrough[output])
        for i, name in enumerate(block.input_labels):
            changes = []
            for t in TIMES:
                for new in (u[i] + 0.123, np.nan):      # the fail-safe's flag sees NaN only
                    du = u.copy()
                    du[i] = new
                    y0, y1 = block.outfcn(t, x, u, {})[j], block.outfcn(t, x, du, {})[j]
                    changes.append(not np.array_equal(y0, y1, equal_nan=True))
            assert any(changes) == (name in declared), (output, name)


# --- sensor faults ---------------------------------------------------------------------

def _series(block, times, u=0.0):
    return np.array([block.outfcn(t, np.zeros(0), np.array([u]), {})[0] for t in times])


def test_noise_rms_and_bandwidth():
    rms, bandwidth, duration, rate = 0.3, 100.0, 20.0, 1000.0
    block = faults.sensor_noise("a_s", rms, bandwidth, seed=7)
    times = np.arange(0.0, duration, 1.0 / rate)
    n = _series(block, times)
    # The mean square over a window of T seconds differs from rms**2 by
    # averages of cos(W t + phi) over the window, one per frequency sum 2 w_k
    # and per pair sum and difference w_j +/- w_k; each is at most
    # min(1, 2 / (|W| T)); sampled at a step h the bound grows by
    # x / sin(x), x = W h / 2 <= 0.63 here, at most 7 %. That bound (4-5 % of
    # the mean square for 20 s; the measured error is about 10x smaller) is a
    # tolerance that holds for every seed, not a tuned one.
    _, _, _, omega, _ = block_info(block).key
    omega, m = np.array(omega), len(omega)
    assert np.all((omega > 0) & (omega <= 2 * np.pi * bandwidth))
    j, k = np.triu_indices(m, 1)
    cap = lambda w: np.minimum(1.0, 2.0 / (np.abs(w) * duration))  # noqa: E731
    bound = (cap(2 * omega).sum() + 2 * (cap(omega[j] - omega[k])
                                         + cap(omega[j] + omega[k])).sum()) / m
    assert bound < 0.06
    assert abs(np.mean(n**2) / rms**2 - 1.0) <= 1.07 * bound
    # Nothing above the bandwidth (Hann window against the leakage of a cut).
    power = np.abs(np.fft.rfft(n * np.hanning(len(n)))) ** 2
    freq = np.fft.rfftfreq(len(n), 1.0 / rate)
    assert power[freq > 1.1 * bandwidth].sum() < 1e-6 * power.sum()
    # Seeded: the same seed gives the same noise, another seed another one; a
    # parameter override scales it.
    again = _series(faults.sensor_noise("a_s", rms, bandwidth, seed=7), times[:50])
    np.testing.assert_array_equal(again, n[:50])
    assert not np.allclose(_series(faults.sensor_noise("a_s", rms, bandwidth, 8), times[:50]),
                           n[:50])
    scaled = block.outfcn(0.123, np.zeros(0), np.array([1.0]), {"noise_a_s_rms": 2 * rms})
    np.testing.assert_allclose(scaled - 1.0, 2 * _series(block, [0.123]), rtol=1e-12)


def test_bias_and_drift_values():
    bias = faults.sensor_bias("a_s", -0.4)
    u = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_allclose(bias.outfcn(2.0, np.zeros(0), u, {}), u - 0.4)
    offsets = {"bias_a_s_offset": np.array([0.0, 1.0, 2.0])}
    np.testing.assert_allclose(bias.outfcn(2.0, np.zeros(0), u, offsets), [[1.0, 3.0, 5.0]])
    drift = faults.sensor_drift("x_s", 0.02, t_start=1.0)
    assert drift.breakpoints == (1.0,)
    y = _series(drift, [0.0, 0.999, 1.0, 2.0, 4.0], u=0.5)
    np.testing.assert_allclose(y, [0.5, 0.5, 0.5, 0.52, 0.56], rtol=0, atol=1e-15)


def test_dropout_nan():
    block = faults.sensor_dropout("a_s", 1.0, 0.5, "nan")
    assert block.breakpoints == (1.0, 1.5) and block.nstates == 0
    y = _series(block, [0.5, 1.0, 1.25, 1.4999, 1.5, 2.0], u=3.0)
    np.testing.assert_array_equal(np.isnan(y), [False, True, True, True, False, False])
    assert np.all(y[~np.isnan(y)] == 3.0)
    forever = faults.sensor_dropout("a_s", 1.0)
    assert forever.breakpoints == (1.0,) and np.isnan(_series(forever, [1e6])[0])


@pytest.mark.slow
def test_dropout_hold_freezes_the_last_healthy_value():
    tau = faults.HOLD_TIME_CONSTANT
    block = faults.sensor_dropout("a_s", 1.0, 0.5, "hold")
    x, u = np.array([0.2]), np.array([0.9])
    dx, y = _evaluate(block, 0.5, x, u)
    np.testing.assert_allclose(dx, [(0.9 - 0.2) / tau])
    np.testing.assert_array_equal(y, [0.9])
    dx, y = _evaluate(block, 1.2, x, u)
    np.testing.assert_array_equal(dx, [0.0])
    np.testing.assert_array_equal(y, [0.2])
    # Driven by sin(2 pi t), the held value is the input about tau earlier
    # (the first-order filter lags a slow sine by tau, to O((w tau)^2) = 4e-5).
    f = 1.0
    t = np.linspace(0.0, 2.0, 2001)
    resp = control.input_output_response(block, t, np.sin(2 * np.pi * f * t)[None],
                                         solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12,
                                                           "max_step": 1e-3})
    during = (t >= 1.01) & (t < 1.49)
    expected = math.sin(2 * np.pi * f * (1.0 - tau))
    np.testing.assert_allclose(resp.outputs[during], expected, atol=1e-4)
    after = t >= 1.5
    np.testing.assert_allclose(resp.outputs[after], np.sin(2 * np.pi * f * t[after]))


def _step_response(block, t):
    return control.input_output_response(
        block, t, np.ones((1, len(t))),
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12, "max_step": 1e-4}).outputs


@pytest.mark.parametrize("order", [1, 3, 6])
def test_delay_lags_step_response_is_the_erlang_cdf(order):
    delay = 0.02
    block = faults.sensor_delay("v_rel", delay, order=order)
    assert block_info(block).feedthrough == {"v_rel": ()}
    t = np.linspace(0.0, 0.1, 201)
    s = order * t / delay
    erlang = 1.0 - np.exp(-s) * sum(s**k / math.factorial(k) for k in range(order))
    np.testing.assert_allclose(_step_response(block, t), erlang, atol=1e-7)


@pytest.mark.slow
def test_delay_pade_step_response():
    delay = 0.02
    first = faults.sensor_delay("v_rel", delay, order=1, method="pade")
    assert block_info(first).feedthrough == {"v_rel": ("v_rel",)}
    t = np.linspace(0.0, 0.1, 201)
    np.testing.assert_allclose(_step_response(first, t), 1.0 - 2.0 * np.exp(-2.0 * t / delay),
                               atol=1e-7)
    # Order 4 against python-control's own Padé transfer function.
    fourth = faults.sensor_delay("v_rel", delay, order=4, method="pade")
    expected = control.step_response(control.tf(*control.pade(delay, 4)), t).outputs
    np.testing.assert_allclose(_step_response(fourth, t), expected, atol=1e-6)
    # The delay is a parameter: doubling it stretches the response in time.
    doubled = control.input_output_response(
        first, 2 * t, np.ones((1, len(t))), params={"delay_v_rel_delay": 2 * delay},
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12, "max_step": 1e-4}).outputs
    np.testing.assert_allclose(doubled, _step_response(first, t), atol=1e-7)


# --- current faults ---------------------------------------------------------------------

def test_stuck_driver_and_lost_mr_effect():
    stuck = faults.driver_stuck(2.0, t_start=1.0)
    lost = faults.mr_effect_lost(t_start=1.0)
    for block, value in ((stuck, 2.0), (lost, 0.0)):
        assert block.input_labels == block.output_labels == ["i"]
        assert block.breakpoints == (1.0,)
        np.testing.assert_array_equal(_series(block, [0.0, 0.99, 1.0, 5.0], u=0.7),
                                      [0.7, 0.7, value, value])
    zero = faults.driver_stuck(0.0)                # from the start
    np.testing.assert_array_equal(_series(zero, [0.0, 3.0], u=1.3), [0.0, 0.0])
    override = stuck.outfcn(2.0, np.zeros(0), np.array([0.7]), {"driver_stuck_current": 1.0})
    np.testing.assert_array_equal(override, [1.0])


def test_slow_coil_is_a_first_order_lag():
    block = faults.slow_coil(0.05)
    dx, y = _evaluate(block, 0.0, np.array([0.5]), np.array([2.0]))
    np.testing.assert_allclose(dx, [(2.0 - 0.5) / 0.05])
    np.testing.assert_array_equal(y, [0.5])
    t = np.linspace(0.0, 0.3, 301)
    np.testing.assert_allclose(_step_response(block, t), 1.0 - np.exp(-t / 0.05), atol=1e-7)


@pytest.mark.parametrize("call, exception, word", [
    (lambda: faults.sensor_noise("a_s", -1.0), ValueError, "rms"),
    (lambda: faults.sensor_noise("a_s", 1.0, seed=1.5), TypeError, "seed"),
    (lambda: faults.sensor_noise("a_s", 1.0, bandwidth=0.0), ValueError, "bandwidth"),
    (lambda: faults.sensor_noise("a_s", 1.0, bandwidth=1e308), ValueError, "bandwidth"),
    (lambda: faults.sensor_bias("a_s", True), TypeError, "offset"),
    (lambda: faults.sensor_bias("a.s", 1.0), ValueError, "signal"),
    (lambda: faults.sensor_bias(3, 1.0), TypeError, "signal"),
    (lambda: faults.sensor_drift("a_s", "1"), TypeError, "rate"),
    (lambda: faults.sensor_drift("a_s", 1.0, t_start=-1.0), ValueError, "t_start"),
    (lambda: faults.sensor_dropout("a_s", 1.0, 0.0), ValueError, "duration"),
    (lambda: faults.sensor_dropout("a_s", 1.0, mode="zero"), ValueError, "mode"),
    (lambda: faults.sensor_dropout("a_s", math.nan), ValueError, "t_start"),
    (lambda: faults.sensor_delay("a_s", 0.0), ValueError, "delay"),
    (lambda: faults.sensor_delay("a_s", 0.01, order=11), ValueError, "order"),
    (lambda: faults.sensor_delay("a_s", 0.01, method="exact"), ValueError, "method"),
    (lambda: faults.driver_stuck(2.5), ValueError, "current"),
    (lambda: faults.driver_stuck(1.0, i_max=0.0), ValueError, "i_max"),
    (lambda: faults.slow_coil(math.inf), ValueError, "time_constant"),
    (lambda: faults.mr_effect_lost(name="a b"), ValueError, "name"),
    (lambda: failsafe(grace_time=-0.1), ValueError, "grace_time"),
    (lambda: failsafe(safe_current=3.0), ValueError, "safe_current"),
    (lambda: failsafe(i_max=False), TypeError, "i_max"),
    (lambda: failsafe(time_constant=0.0), ValueError, "time_constant"),
])
def test_bad_arguments_name_the_argument(call, exception, word):
    with pytest.raises(exception, match=word):
        call()


# --- fail-safe -------------------------------------------------------------------------

def test_failsafe_policy_pointwise():
    block = failsafe(grace_time=0.05, safe_current=0.5, i_max=2.0)
    tau = TIME_CONSTANT
    # Valid commands pass through, saturated; the held value tracks them and
    # the timer decays.
    x = np.array([[0.3, 0.3, 0.3], [0.2, 0.0, 1.0]])
    dx, y = _evaluate(block, 0.0, x, np.array([[-1.0, 0.7, 3.0]]))
    np.testing.assert_array_equal(y, [[0.0, 0.7, 2.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(dx, [[-0.3 / tau, 0.4 / tau, 1.7 / tau], [-0.2 / tau, 0.0,
                                                                          -1.0 / tau]])
    # Invalid commands: the held value within the grace time, the safe
    # current after it; the flag set; held value frozen, timer at rate 1.
    x = np.array([[0.8] * 6, [0.0, 0.049, 0.05, 0.3, 0.01, 10.0]])
    u = np.array([[np.nan, np.inf, -np.inf, np.nan, np.inf, np.nan]])
    dx, y = _evaluate(block, 0.0, x, u)
    np.testing.assert_array_equal(y, [[0.8, 0.8, 0.5, 0.5, 0.8, 0.5], [1.0] * 6])
    np.testing.assert_array_equal(dx, [[0.0] * 6, [1.0] * 6])
    # A held value outside [0, i_max] (a user's initial state) is saturated.
    _, y = _evaluate(block, 0.0, np.array([5.0, 0.0]), np.array([np.nan]))
    np.testing.assert_array_equal(y, [2.0, 1.0])
    # grace_time = 0: the safe current at once.
    _, y = _evaluate(failsafe(0.0, 1.2), 0.0, np.array([0.8, 0.0]),
                     np.array([np.nan]))
    np.testing.assert_array_equal(y, [1.2, 1.0])


def _command(xp, t):
    """0.8 A, invalid (NaN) on [1, 1.2), then 0.3 A."""
    t = xp.asarray(t)
    return xp.where(t < 1.0, 0.8, xp.where(t < 1.2, xp.nan, 0.3))


def _rk4_failsafe(block, xp, dt, steps, scan=None):
    """RK4 of the fail-safe block driven by :func:`_command`.

    Returns the states, outputs and first-stage derivatives after each step.
    """

    def f(t, x):
        return block.updfcn(t, x, xp.reshape(_command(xp, t), (1,)), {})

    def step(x, k):
        t = k * dt
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x1 = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y = block.outfcn(t + dt, x1, xp.reshape(_command(xp, t + dt), (1,)), {})
        return x1, (x1, y, k1)

    x0 = xp.asarray([0.8, 0.0])
    if scan is not None:
        return scan(step, x0, xp.arange(steps))[1]
    out, x = [], x0
    for k in range(steps):
        x, row = step(x, k)
        out.append(row)
    return tuple(np.stack([row[i] for row in out]) for i in range(3))


def _check_failsafe_run(dt, x, y, k):
    x, y, k = np.asarray(x), np.asarray(y), np.asarray(k)
    t = dt * np.arange(1, len(x) + 1)
    assert np.all(np.isfinite(y)) and np.all(np.isfinite(x)) and np.all(np.isfinite(k))
    current, flag = y[:, 0], y[:, 1]
    before, hold = t < 1.0 - 1e-9, (t >= 1.0) & (t < 1.049)
    safe, after = (t > 1.051) & (t < 1.2), t >= 1.2
    np.testing.assert_allclose(current[before], 0.8, atol=1e-12)
    np.testing.assert_allclose(current[hold], 0.8, atol=1e-9)
    np.testing.assert_array_equal(current[safe], 0.5)
    np.testing.assert_allclose(current[after], 0.3)
    np.testing.assert_array_equal(flag[before | after], 0.0)
    np.testing.assert_array_equal(flag[hold | safe], 1.0)
    # The timer counts the outage (0.2 s) and resets within a few ms after.
    assert abs(x[t < 1.2 - 1e-9][-1, 1] - 0.2) < 1e-3
    assert x[np.searchsorted(t, 1.25), 1] < 1e-9


def test_failsafe_policy_rk4_numpy():
    _check_failsafe_run(5e-4, *_rk4_failsafe(failsafe(), np, 5e-4, 3000))


def test_failsafe_policy_rk4_jax_scan():
    jax = pytest.importorskip("jax")
    with jax.enable_x64(True):
        import jax.numpy as jnp

        run = jax.jit(lambda: _rk4_failsafe(failsafe(), jnp, 5e-4, 3000,
                                            scan=jax.lax.scan))
        x, y, k = run()
        assert y.dtype == jnp.float64
    _check_failsafe_run(5e-4, x, y, k)


def test_failsafe_alone_on_python_control():
    """python-control's solver with NaN in the command: hold, safe current, flag, finite.

    A lone block only: inside ``control.interconnect`` a NaN signal cannot be
    carried (python-control's fixed-point iteration over the connection maps
    never converges, since NaN != NaN, and reports an algebraic loop).
    """
    block = failsafe(grace_time=0.05, safe_current=0.5)
    t = np.linspace(0.0, 0.6, 601)
    command = np.where((t >= 0.2) & (t < 0.4), np.nan, 1.0)
    resp = control.input_output_response(
        block, t, command[None], X0=[1.0, 0.0],
        solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12, "max_step": 1e-3})
    assert np.all(np.isfinite(resp.outputs)) and np.all(np.isfinite(resp.states))
    i, flag = resp.outputs
    # The input is interpolated linearly, so the outage starts a sample early.
    np.testing.assert_array_equal(flag[(t > 0.2) & (t < 0.399)], 1.0)
    np.testing.assert_array_equal(flag[(t < 0.199) | (t > 0.4)], 0.0)
    np.testing.assert_allclose(i[(t > 0.2) & (t < 0.248)], 1.0, atol=1e-6)   # held
    np.testing.assert_array_equal(i[(t > 0.251) & (t < 0.399)], 0.5)        # safe current
    np.testing.assert_array_equal(i[t > 0.4], 1.0)                          # recovered


def test_current_faults_in_a_hand_wired_quarter_car():
    """Fail-safe -> driver -> slow coil -> stuck driver -> damper -> plant, wired by hand.

    Depends only on the signal names of ``quarter_car``, ``mr_damper`` and
    ``current_driver``, not on ``closed_loop``.
    """
    from mrcontrol import quarter_car
    from mrcontrol.damper import current_driver, mr_damper

    system = control.interconnect(
        [quarter_car(), mr_damper(), current_driver(), failsafe(),
         faults.slow_coil(0.01), faults.driver_stuck(0.0, t_start=0.3)],
        connections=[["plant.F_MR", "damper.F_MR"], ["damper.v_rel", "plant.v_rel"],
                     ["driver.i_cmd", "failsafe.i_cmd"], ["slow_coil.i", "driver.i"],
                     ["driver_stuck.i", "slow_coil.i"], ["damper.i", "driver_stuck.i"]],
        inplist=["plant.x_r", "failsafe.i_cmd"], inputs=["x_r", "i_cmd"],
        outlist=["plant.a_s", "driver_stuck.i", "failsafe.failsafe_active"],
        outputs=["a_s", "i", "failsafe_active"], check_unused=False)
    # the numpy engine (fixed-step RK4 at 1 ms), cutting its steps at the
    # road step and at the stuck driver's start
    resp = mrcontrol.simulate(system, mrcontrol.step(0.05, 0.05), 0.5, engine="numpy",
                              inputs={"i_cmd": 3.0})
    assert np.all(np.isfinite(resp.outputs)) and np.all(np.isfinite(resp.states))
    t = resp.time
    a_s, i, flag = (resp.outputs[name] for name in ("a_s", "i", "failsafe_active"))
    np.testing.assert_array_equal(flag, 0.0)
    # 3 A saturated to 2 A, lagged by the coil (10 ms; RK4's error at h / tau
    # = 0.1 is ~1e-6 of the current), then stuck at 0 A.
    np.testing.assert_allclose(i[t < 0.3], 2.0 * (1.0 - np.exp(-t[t < 0.3] / 0.01)), atol=1e-5)
    np.testing.assert_array_equal(i[t >= 0.3], 0.0)
    assert np.abs(a_s).max() > 1.0


# --- faults in closed_loop, on the engines ----------------------------------------------

import mrcontrol  # noqa: E402  (the wiring tests use the public API)

#: Signals every wired-loop test records: what the fault study measures, the
#: current in the damper and the fail-safe's flag. (Not the controller's raw
#: command: during a NaN dropout it is NaN by design, and the engines refuse
#: a non-finite response.)
LOOP_OUTPUTS = ["x_s", "a_p", "suspension_travel", "tyre_force", "F_MR", "i",
                "failsafe_active"]

#: One factory per fault kind for a controller reading ``signal``; switched
#: faults start at 0.1 s, after the road step at 0.05 s.
LOOP_FAULTS = {
    "noise": lambda s: faults.sensor_noise(s, 0.05, bandwidth=50.0, seed=1),
    "bias": lambda s: faults.sensor_bias(s, 0.05),
    "drift": lambda s: faults.sensor_drift(s, 0.5, t_start=0.1),
    "dropout_nan": lambda s: faults.sensor_dropout(s, 0.1, 0.05, "nan"),
    "dropout_hold": lambda s: faults.sensor_dropout(s, 0.1, 0.05, "hold"),
    "delay": lambda s: faults.sensor_delay(s, 0.01),
    "stuck_0": lambda s: faults.driver_stuck(0.0, t_start=0.1),
    "stuck_max": lambda s: faults.driver_stuck(2.0, t_start=0.1),
    "slow_coil": lambda s: faults.slow_coil(0.02),
    "mr_lost": lambda s: faults.mr_effect_lost(t_start=0.1),
}
#: Controllers (by name) and the sensor signal their sensor faults act on: a
#: force law (through the inverse model) and a current law reading a filtered
#: acceleration.
LOOP_CONTROLLERS = {"skyhook": "v_s", "add": "a_s"}
ROAD = mrcontrol.step(0.05, 0.05)
_CLEAN = {}          # fault-free runs by controller, shared by the parametrized cases


def _loop(controller, fault_list, failsafe_block=True):
    return mrcontrol.closed_loop(mrcontrol.make_controller(controller),
                                 damper=mrcontrol.paper.paper_damper(), faults=fault_list,
                                 failsafe=mrcontrol.failsafe() if failsafe_block else None)


def _run(loop, duration=0.25, engine="numpy"):
    batch = mrcontrol.simulate_batch(loop, ROAD, duration, engine=engine,
                                     outputs=LOOP_OUTPUTS)
    return batch.time, {name: batch.outputs[k, 0] for k, name in enumerate(LOOP_OUTPUTS)}


def _assert_bounded(signals):
    # The engines already refuse a non-finite response; bounded means physical too.
    assert np.max(np.abs(signals["suspension_travel"])) < 0.2
    assert np.max(np.abs(signals["tyre_force"])) < 2e4
    assert np.all((signals["i"] >= 0.0) & (signals["i"] <= 2.0))


# the skyhook half runs in the default suite, the ADD half (the slower law) under -m slow
@pytest.mark.parametrize("controller", [pytest.param(c, marks=pytest.mark.slow) if c == "add"
                                        else c for c in sorted(LOOP_CONTROLLERS)])
@pytest.mark.parametrize("kind", sorted(LOOP_FAULTS))
def test_each_fault_in_a_closed_loop_stays_bounded(kind, controller):
    fault = LOOP_FAULTS[kind](LOOP_CONTROLLERS[controller])
    time, signals = _run(_loop(controller, [fault]), 0.2)
    _assert_bounded(signals)
    engaged = signals["failsafe_active"] > 0.5
    assert engaged.any() == (kind == "dropout_nan")      # only an invalid command engages it
    healthy = time < 0.1 - 1e-9
    if controller not in _CLEAN:
        _CLEAN[controller] = _run(_loop(controller, []), duration=0.1)[1]
    clean = _CLEAN[controller]
    if kind not in ("noise", "bias", "delay", "slow_coil"):   # faults switched at 0.1 s
        np.testing.assert_allclose(signals["x_s"][healthy], clean["x_s"][:healthy.sum()],
                                   rtol=0, atol=1e-12)
    if kind in ("stuck_0", "mr_lost"):
        np.testing.assert_array_equal(signals["i"][time >= 0.1], 0.0)
    if kind == "stuck_max":
        np.testing.assert_array_equal(signals["i"][time >= 0.1], 2.0)


@pytest.mark.slow
def test_all_faults_at_once_agree_on_every_engine():
    """Sensor faults chained on one signal and current faults chained: three engines agree."""
    chain = [LOOP_FAULTS[k]("v_s") for k in ("noise", "bias", "drift", "dropout_hold",
                                              "delay")]
    chain += [LOOP_FAULTS[k]("v_s") for k in ("slow_coil", "stuck_max")]
    loop = _loop("skyhook", chain)
    # rtol 1e-5 leaves the reference within 1e-4 of rtol 1e-7 (measured), far
    # inside the 1 % compared here, in half the time
    reference = mrcontrol.simulate(loop, ROAD, 0.12, engine="python-control",
                                   solve_ivp_kwargs={"rtol": 1e-5, "atol": 1e-10})
    for engine in [e for e in mrcontrol.engine.available_engines() if e != "python-control"]:
        _, signals = _run(loop, 0.12, engine)
        _assert_bounded(signals)
        for name in ("x_s", "suspension_travel"):
            ref = reference.outputs[name]
            assert np.max(np.abs(signals[name] - ref)) <= 1e-2 * np.max(np.abs(ref)), name
        np.testing.assert_array_equal(signals["i"][reference.time >= 0.1], 2.0)


@pytest.mark.parametrize("engine", ["numpy", "jax"])
@pytest.mark.parametrize("controller", sorted(LOOP_CONTROLLERS))
def test_failsafe_engages_on_a_nan_dropout_and_the_flag_shows_it(controller, engine):
    if engine == "jax":
        pytest.importorskip("jax")
    signal_name = LOOP_CONTROLLERS[controller]
    dropout = faults.sensor_dropout(signal_name, 0.1, 0.1, "nan")
    time, signals = _run(_loop(controller, [dropout]), 0.3, engine)
    _assert_bounded(signals)
    flag, current = signals["failsafe_active"], signals["i"]
    during = (time >= 0.1) & (time < 0.2)
    np.testing.assert_array_equal(flag[during], 1.0)
    np.testing.assert_array_equal(flag[~during], 0.0)
    # Hold the last valid command for the grace time (50 ms), then the safe current. That
    # command is the one of the last stage evaluated before the outage: for a law that
    # switches within a step (ADD) it need not be the last sample's.
    start = np.searchsorted(time, 0.1)
    held = current[start]
    np.testing.assert_allclose(current[(time >= 0.1) & (time < 0.148)], held, atol=0.05)
    if controller == "skyhook":
        assert held == pytest.approx(current[start - 1], abs=0.05)
    np.testing.assert_array_equal(current[(time > 0.151) & (time < 0.2)],
                                  mrcontrol.loop.DEFAULT_SAFE_CURRENT)
    assert not np.all(current[time > 0.21] == mrcontrol.loop.DEFAULT_SAFE_CURRENT)   # recovered


def test_a_stateful_controller_recovers_after_a_dead_sensor():
    """The PID freezes its states while its input is NaN, so the fail-safe lets go after."""
    dropout = faults.sensor_dropout("v_s", 0.1, 0.05, "nan")
    time, signals = _run(_loop("pid", [dropout]), 0.2)
    flag = signals["failsafe_active"]
    # (0.1 + 0.05 rounds just above 0.15: the sample at 0.15 is still in the outage.)
    np.testing.assert_array_equal(flag[(time >= 0.1) & (time < 0.1495)], 1.0)
    np.testing.assert_array_equal(flag[time > 0.1505], 0.0)


@pytest.mark.parametrize("engine", ["numpy", "jax"])
def test_nan_dropout_without_failsafe_is_a_clear_error(engine):
    if engine == "jax":
        pytest.importorskip("jax")
    loop = _loop("skyhook", [faults.sensor_dropout("v_s", 0.1, 0.05, "nan")],
                 failsafe_block=False)
    with pytest.raises(ValueError) as caught:
        mrcontrol.simulate(loop, ROAD, 0.2, engine=engine)
    message = str(caught.value)
    # Names a signal (quoted) and the time the NaN appears (0.1 s, within a sample).
    named = re.search(r"'(\w+)'.*t = ([0-9.e+-]+) s", message)
    assert named, message
    assert 0.1 <= float(named.group(2)) <= 0.1015, message
    if engine == "numpy":        # the block that refuses it says what to do
        assert "i_cmd" in message and "failsafe" in message


def test_simulate_accepts_a_supervised_loop_during_a_nan_dropout():
    loop = _loop("skyhook", [faults.sensor_dropout("v_s", 0.1, 0.05, "nan")])
    response = mrcontrol.simulate(loop, ROAD, 0.2, engine="numpy")
    assert response.outputs["failsafe_active"].max() == 1.0

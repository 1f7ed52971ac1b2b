"""The fixed-step schemes: Butcher tableaux that the numpy and JAX engines share.

Each scheme is run on a damped oscillator driven by a sine road, whose exact
response is known in closed form, at steps h, h/2, h/4: the error must fall
as h**order (observed order within 0.2 of the theory). The stage inputs are
the road at the scheme's nodes, so a scheme sampling its inputs at the wrong
times would converge at a lower order.
"""

import importlib.util
import math
from fractions import Fraction

import numpy as np
import pytest

import mrcontrol
from mrcontrol.blocks import make_block, namespace
from mrcontrol.engine import solvers
from mrcontrol.engine.core import TimeGrid

HAS_JAX = importlib.util.find_spec("jax") is not None
ENGINES = ["numpy", pytest.param("jax", marks=pytest.mark.skipif(not HAS_JAX,
                                                                 reason="JAX not installed"))]

OMEGA, ZETA = 2 * math.pi * 2.0, 0.2          # natural frequency (rad/s), damping ratio
AMPLITUDE, FREQUENCY = 0.01, 1.5              # the road: 1 cm at 1.5 Hz
DURATION, H = 2.0, 0.02                       # s; the coarsest step, also the output period

#: Kutta's third-order scheme: its third stage uses both earlier slopes, so it
#: runs the engines' general (not bidiagonal) path.
KUTTA3 = solvers.ButcherTableau("kutta3", 3, ((), (Fraction(1, 2),), (-1, 2)),
                                (Fraction(1, 6), Fraction(2, 3), Fraction(1, 6)),
                                (0, Fraction(1, 2), 1))


def _oscillator():
    """``x'' + 2 zeta omega x' + omega**2 x = omega**2 x_r``, output ``x``."""
    def update(t, x, u, params):
        xp = namespace(x, u)
        return xp.stack([x[1], -OMEGA ** 2 * x[0] - 2 * ZETA * OMEGA * x[1]
                         + OMEGA ** 2 * u[0]])

    def output(t, x, u, params):
        return namespace(x, u).stack([x[0]])

    return make_block(update, output, inputs=["x_r"], outputs=["x"], states=["x", "v"],
                      name="oscillator", feedthrough={"x": []})


def _exact(t):
    """The oscillator's response from rest to ``A sin(2 pi f t)``."""
    w = 2 * math.pi * FREQUENCY
    gain = OMEGA ** 2 / (OMEGA ** 2 - w ** 2 + 2j * ZETA * OMEGA * w)
    particular = AMPLITUDE * np.imag(gain * np.exp(1j * w * t))
    p0, v0 = AMPLITUDE * gain.imag, AMPLITUDE * w * gain.real
    wd = OMEGA * math.sqrt(1 - ZETA ** 2)
    c1 = -p0
    c2 = (-v0 + ZETA * OMEGA * c1) / wd
    return particular + np.exp(-ZETA * OMEGA * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))


def _errors(solver, engine):
    system, road = _oscillator(), mrcontrol.sine_road(AMPLITUDE, FREQUENCY)
    errors = []
    for step in (H, H / 2, H / 4):
        response = mrcontrol.simulate(system, road, DURATION, dt=H, step=step, engine=engine,
                                      solver=solver)
        errors.append(np.max(np.abs(response.outputs["x"] - _exact(response.time))))
    return np.array(errors)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("solver", [*solvers.SOLVERS.values(), KUTTA3], ids=lambda s: s.name)
def test_observed_order(solver, engine):
    errors = _errors(solver, engine)
    orders = np.log2(errors[:-1] / errors[1:])
    # the smallest error (RK4 at h/4: about 1e-9 m) stays far above rounding (1e-16 m)
    assert errors[-1] > 1e-12
    assert np.all(np.abs(orders - solver.order) < 0.2), (solver.name, errors, orders)


def _classical_rk4(duration, h):
    """The oscillator with classical RK4 written out, the road at t, t + h/2, t + h."""
    block = _oscillator()
    road = mrcontrol.sine_road(AMPLITUDE, FREQUENCY)

    def f(t, x):
        return block.updfcn(t, x, np.array([road(t)]), {})

    x, out = np.zeros(2), [0.0]
    for n in range(int(round(duration / h))):
        t = n * h
        k1 = f(t, x)
        k2 = f(t + h / 2, x + (h / 2) * k1)
        k3 = f(t + h / 2, x + (h / 2) * k2)
        k4 = f(t + h, x + h * k3)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x[0])
    return np.array(out)


@pytest.mark.parametrize("engine", ENGINES)
def test_rk4_is_classical_runge_kutta(engine):
    # the same scheme, written out: equal to rounding (the steps are the same
    # arithmetic; the grid's times may differ from n * h by an ulp)
    response = mrcontrol.simulate(_oscillator(), mrcontrol.sine_road(AMPLITUDE, FREQUENCY),
                                  0.5, dt=1e-3, engine=engine, solver="rk4")
    expected = _classical_rk4(0.5, 1e-3)
    assert np.max(np.abs(response.outputs["x"] - expected)) < 1e-13


@pytest.mark.slow
def test_rk4_default_unchanged_on_a_loop():
    # The skyhook loop on the paper's step, 1 s, numpy engine: the value of the
    # RK4 engine before the schemes became tableaux (bit-identical steps).
    loop = mrcontrol.closed_loop("skyhook")
    default = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0, engine="numpy")
    named = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0, engine="numpy",
                               solver=solvers.RK4)
    assert np.array_equal(default.outputs["a_p"], named.outputs["a_p"])
    assert float(mrcontrol.rms(default, "a_p")) == pytest.approx(5.447174228142651,
                                                                   rel=1e-12, abs=0)


def _short_step():
    return mrcontrol.step(0.05, 0.05)            # the step inside the first 0.3 s


def test_schemes_differ_and_batch_takes_a_solver():
    # a scheme is not ignored: Heun's answer is not RK4's, on simulate_batch too
    loop = mrcontrol.closed_loop("skyhook")
    rk4 = mrcontrol.simulate_batch(loop, _short_step(), 0.3, engine="numpy", n=2)
    heun = mrcontrol.simulate_batch(loop, _short_step(), 0.3, engine="numpy", n=2,
                                    solver="heun")
    difference = np.max(np.abs(rk4.outputs["a_p"] - heun.outputs["a_p"]))
    assert 1e-6 < difference < 0.1 * np.max(np.abs(rk4.outputs["a_p"]))


def test_tableaux():
    for tableau in solvers.SOLVERS.values():
        assert solvers.get_solver(tableau.name) is tableau
        if tableau.implicit:
            continue
        assert sum(tableau.b) == 1
        assert all(sum(row) == c for row, c in zip(tableau.a, tableau.c))
        assert tableau.nodes[0] == 0.0 and tableau.nodes[-1] == 1.0
    assert solvers.RK4.nodes == (0.0, 0.5, 1.0)
    assert solvers.BOSH3.nodes == (0.0, 0.5, 0.75, 1.0)
    assert solvers.BOSH3.node_index == (0, 1, 2)
    assert solvers.RK4.node_index == (0, 1, 1, 2)
    assert solvers.RK4.bidiagonal and not KUTTA3.bidiagonal
    # the config knows every registered name (it sits below the engine)
    assert set(mrcontrol.config.SOLVER_NAMES) == set(solvers.SOLVERS)
    assert solvers.get_solver(None) is solvers.RK4


def test_stage_times_follow_the_nodes():
    grid = TimeGrid(0.01, 0.01, 0.005, [0.004])
    times = grid.stage_times(solvers.BOSH3.nodes)
    assert times.shape == grid.shape + (4,)
    np.testing.assert_allclose(times[0, 0], [0.0, 0.002, 0.003, 0.004], atol=1e-15)
    assert times[0, 0, -1] < 0.004                 # the end as its left limit
    np.testing.assert_allclose(times[0, 1], [0.004, 0.0045, 0.00475, 0.005], atol=1e-15)


def test_default_from_config():
    loop = mrcontrol.closed_loop("skyhook")
    heun = mrcontrol.simulate(loop, _short_step(), 0.3, engine="numpy", solver="heun")
    rk4 = mrcontrol.simulate(loop, _short_step(), 0.3, engine="numpy")
    try:
        mrcontrol.config.set_defaults("engine", solver="heun")
        assert mrcontrol.config.defaults["engine.solver"] == "heun"
        default = mrcontrol.simulate(loop, _short_step(), 0.3, engine="numpy")
    finally:
        mrcontrol.config.reset_defaults()
    assert np.array_equal(default.outputs["a_p"], heun.outputs["a_p"])
    assert not np.array_equal(default.outputs["a_p"], rk4.outputs["a_p"])


@pytest.mark.parametrize("bad, error", [("rk5", ValueError), ("RK4", ValueError),
                                        (4, TypeError), (["rk4"], TypeError)])
def test_bad_solver(bad, error):
    loop = mrcontrol.closed_loop("skyhook")
    with pytest.raises(error, match="solver") as info:
        mrcontrol.simulate(loop, mrcontrol.paper_step(), 0.1, engine="numpy", solver=bad)
    if error is ValueError:
        assert all(name in str(info.value) for name in solvers.SOLVERS)
    with pytest.raises(error, match="solver"):
        mrcontrol.simulate_batch(loop, mrcontrol.paper_step(), 0.1, engine="numpy",
                                 solver=bad)
    with pytest.raises(error, match="solver"):
        mrcontrol.config.set_defaults("engine", solver=bad)
    assert mrcontrol.config.defaults["engine.solver"] == "rk4"


def test_python_control_refuses_another_scheme():
    loop = mrcontrol.closed_loop("skyhook")
    with pytest.raises(ValueError, match="solver 'heun'.*solve_ivp"):
        mrcontrol.simulate(loop, mrcontrol.paper_step(), 0.1, engine="python-control",
                           solver="heun")


@pytest.mark.parametrize("kwargs, match", [
    ({"b": (1.0,), "c": (0.0, 1.0), "a": ((), (1.0,))}, "same number"),
    ({"a": ((), (0.5,)), "b": (0.5, 0.5), "c": (0, 1)}, r"a\[1\] must sum"),
    ({"a": ((), (1, 2)), "b": (0.5, 0.5), "c": (0, 1)}, r"a\[1\] must hold 1"),
    ({"a": ((), (1,)), "b": (0.5, 0.6), "c": (0, 1)}, "b must sum to 1"),
    ({"a": ((), (-1,)), "b": (0.5, 0.5), "c": (0, -1)}, "c must start at 0"),
])
def test_bad_tableau(kwargs, match):
    with pytest.raises(ValueError, match=match):
        solvers.ButcherTableau("bad", 2, **kwargs)
    with pytest.raises(ValueError, match="order"):
        solvers.ButcherTableau("bad", 0, ((),), (1,), (0,))
    with pytest.raises(TypeError, match="b must hold real"):
        solvers.ButcherTableau("bad", 1, ((),), ("1",), (0,))


# -- the linearly implicit (Rosenbrock) scheme for stiff blocks -------------------------

RATE = 1e5          # 1/s: a lag 100 times faster than RK4 at 1 ms can follow (2.8e3 1/s)


def _stiff_lag(declare=True):
    """``x' = -RATE (x - x_r)``, output ``x``; the state declared stiff."""
    def update(t, x, u, params):
        return -RATE * (x - u)

    def output(t, x, u, params):
        return 1.0 * x

    block = make_block(update, output, inputs=["x_r"], outputs=["x"], states=["x"],
                       name="lag", feedthrough={"x": []})
    if declare:
        block.mrcontrol_stiff_states = ("x",)
    return block


def test_rosenbrock_tableau():
    ros3 = solvers.ROS3
    assert ros3.implicit and not solvers.RK4.implicit
    assert ros3.nodes == (0.0, ros3.gamma, 1.0) and ros3.node_index == (0, 1, 1)
    assert ros3.gammas[0] == ros3.gamma and ros3.stages == 3
    # the inputs' rate from their samples: exact for a quadratic in time
    w = np.array(ros3.rate_weights)
    nodes = np.array(ros3.nodes)
    assert w @ (2.0 + 3.0 * nodes - 5.0 * nodes ** 2) == pytest.approx(3.0, rel=1e-12)
    assert solvers.get_solver(None, stiff=True) is ros3
    assert solvers.get_solver(None) is solvers.RK4


@pytest.mark.parametrize("kwargs, match", [
    ({"gamma": 0.0}, "gamma must be > 0"),
    ({"m": (1.0,), "gammas": (0.5,)}, "a must hold 1 rows"),
    ({"a": ((), (1.0, 2.0))}, r"a\[1\] must hold 1"),
    ({"gammas": (0.3, 0.1)}, "gammas must hold 2"),
    ({"alpha": (0.5, 1.0)}, "alpha must hold 2"),
])
def test_bad_rosenbrock_tableau(kwargs, match):
    good = {"gamma": 0.5, "a": ((), (1.0,)), "c": ((), (-2.0,)), "m": (1.5, 0.5),
            "gammas": (0.5, -0.5), "alpha": (0.0, 1.0)}
    solvers.RosenbrockTableau("ok", 2, **good)
    with pytest.raises(ValueError, match=match):
        solvers.RosenbrockTableau("bad", 2, **{**good, **kwargs})
    with pytest.raises(TypeError, match="m must hold real"):
        solvers.RosenbrockTableau("bad", 2, **{**good, "m": ("1", 0.5)})


@pytest.mark.parametrize("engine", ENGINES)
def test_stiff_block_picks_rosenbrock(engine):
    # declared stiff: ROS3 at 1 ms follows the lag (it settles within a step, to the
    # road to the scheme's error, measured 3e-6 of the amplitude);
    # RK4 at the same step diverges (RATE h = 100, beyond its stability limit 2.8)
    road = mrcontrol.sine_road(AMPLITUDE, FREQUENCY)
    response = mrcontrol.simulate(_stiff_lag(), road, 0.5, engine=engine)
    lag = 1.0 / RATE                    # the lag's delay, s
    expected = AMPLITUDE * np.sin(2 * np.pi * FREQUENCY * (response.time - lag))
    assert np.max(np.abs(response.outputs["x"][20:] - expected[20:])) < 1e-5 * AMPLITUDE
    with pytest.raises(ValueError, match="diverged|not finite"):
        mrcontrol.simulate(_stiff_lag(), road, 0.5, engine=engine, solver="rk4")
    with pytest.raises(ValueError, match="diverged|not finite"):
        mrcontrol.simulate(_stiff_lag(declare=False), road, 0.5, engine=engine)


def test_a_stiff_declaration_follows_a_renamed_block():
    # closed_loop renames a user's damper block to "damper": its stiffness must follow
    from mrcontrol.blocks.declaration import renamed
    from mrcontrol.engine.graph import stiff_states

    out = renamed(_stiff_lag(), "damper")
    assert out.name == "damper" and stiff_states(out) == ("x",)
    assert stiff_states(renamed(_stiff_lag(declare=False), "damper")) == ()


def test_bad_stiff_declaration():
    block = _stiff_lag()
    block.mrcontrol_stiff_states = ("q",)
    with pytest.raises(ValueError, match="stiff states \\['q'\\].*states are \\['x'\\]"):
        mrcontrol.simulate(block, mrcontrol.paper_step(), 0.1, engine="numpy")


@pytest.mark.slow
@pytest.mark.skipif(not HAS_JAX, reason="JAX not installed")
def test_difference_jacobian_matches_jax():
    # the numpy engine's two-sided differences against JAX's forward mode, on the
    # Bouc-Wen loop away from its switches (the differences: 1e-6 relative)
    import jax
    import jax.numpy as jnp

    from mrcontrol.damper import SpencerBoucWen
    from mrcontrol.engine.core import jacobian, make_functions
    from mrcontrol.engine.graph import system_graph

    graph = system_graph(mrcontrol.closed_loop("skyhook", damper=SpencerBoucWen()))
    params = graph.params()
    rng = np.random.default_rng(0)
    x = np.zeros((graph.nstates, 2))
    x[:6] = rng.normal(0.0, [[0.01], [0.01], [0.01], [0.3], [0.3], [0.3]], (6, 2))
    for leaf in graph.leaves:          # the Bouc-Wen states x, y, z, u
        if leaf.block.nstates == 4:
            x[leaf.states] = [[0.002, -0.001], [0.001, 0.0], [0.004, -0.003], [1.0, 0.5]]
    u, rate = [np.array([0.01])], [np.array([0.2])]
    derivative = make_functions(graph, np)[0]
    f_np, _, j_np, t_np = jacobian(derivative, 0.1, x, u, params, rate=rate)
    jderivative = make_functions(graph, jnp)[0]
    with jax.enable_x64(True):
        f_jx, _, j_jx, t_jx = jax.jit(lambda x, u, p, r: jacobian(jderivative, 0.1, x, [u], p,
                                                                  rate=[r]))(
            jnp.asarray(x), jnp.asarray(u[0]), {k: jnp.asarray(v) for k, v in params.items()},
            jnp.asarray(rate[0]))
    np.testing.assert_allclose(f_np, np.asarray(f_jx), rtol=1e-12, atol=1e-9)
    scale = np.max(np.abs(np.asarray(j_jx)), axis=2, keepdims=True) + 1.0
    assert np.max(np.abs(j_np - np.asarray(j_jx)) / scale) < 1e-5
    np.testing.assert_allclose(t_np, np.asarray(t_jx), rtol=1e-5, atol=1e-3)

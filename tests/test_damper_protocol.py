"""The damper-model protocol: a user's model in blocks and loops, the Bouc-Wen inverse."""

import warnings

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import ChoiPolynomialDamper, SpencerBoucWen, closed_loop, simulate, skyhook
from mrcontrol.blocks import block_info, namespace
from mrcontrol.damper import AccelerationBranch, DamperModel, damper_inverse, mr_damper


class HeatedBingham(DamperModel):
    """A user's model: Bingham damper whose yield force fades as the coil heats.

    ``F = c v + (f0 + k i) (1 - fade theta) tanh(w / v0)`` with ``w`` the
    piston velocity through a 5 ms filter and ``theta`` a heating index
    (A^2) that follows ``i^2`` in 50 ms: a model with two states, one of
    which reads the current, so its inverse needs both states.
    """

    state_names = ("w", "theta")
    i_max = 2.0

    def __init__(self, c=1500.0, f0=100.0, k=600.0, v0=0.02, fade=0.1):
        self.c, self.f0, self.k, self.v0, self.fade = c, f0, k, v0, fade

    def derivative_xp(self, state, velocity, current):
        xp = namespace(state, velocity, current)
        return xp.stack([(velocity - state[0]) / 5e-3, (current * current - state[1]) / 0.05])

    def _shape(self, state):
        return (1.0 - self.fade * state[1]) * namespace(state).tanh(state[0] / self.v0)

    def force_xp(self, state, velocity, current):
        return self.c * velocity + (self.f0 + self.k * current) * self._shape(state)

    def current_xp(self, force, velocity, state):
        xp = namespace(force, velocity, state)
        shape = self._shape(state)
        ok = xp.abs(shape) > 1e-9
        yield_force = (force - self.c * velocity) / xp.where(ok, shape, 1.0)
        return xp.where(ok, xp.clip((yield_force - self.f0) / self.k, 0.0, self.i_max), 0.0)


class DuckBingham:
    """A static model that does not subclass DamperModel (structural typing)."""

    state_names = ()
    i_max = 2.0

    def force_xp(self, state, velocity, current):
        return 1500.0 * velocity + (100.0 + 600.0 * current) * namespace(velocity).tanh(
            velocity / 0.02)

    def current_xp(self, force, velocity, state):
        xp = namespace(force, velocity)
        shape = xp.tanh(velocity / 0.02)
        ok = xp.abs(shape) > 1e-9
        current = ((force - 1500.0 * velocity) / xp.where(ok, shape, 1.0) - 100.0) / 600.0
        return xp.where(ok, xp.clip(current, 0.0, 2.0), 0.0)


ROAD = mrcontrol.bump(0.05, 2.0, 10.0, 0.05)


def _states(resp, block, names):
    labels = list(resp.state_labels)
    return np.vstack([np.asarray(resp.states[labels.index(f"{block}_{s}")]) for s in names])


# -- the protocol of the built-in models ----------------------------------

def test_built_in_models_implement_the_protocol():
    choi, bw = ChoiPolynomialDamper(), SpencerBoucWen()
    assert (choi.state_names, choi.n_states, choi.has_inverse) == (("z",), 1, True)
    assert (bw.state_names, bw.has_inverse, bw.force_reads_current) == (
        ("x", "y", "z", "u"), True, False)
    # Choi's protocol force is its force on the blend of the default branch.
    z, v = 0.1, 0.1005
    w = float(AccelerationBranch().upper_weight(z, v))
    assert float(choi.state_force([z], v, 1.2)) == pytest.approx(float(choi.force(v, 1.2, w)),
                                                                 rel=1e-12)
    state = np.array([0.002, 0.001, 0.004, 1.0])
    assert bw.state_force(state, 0.1, 0.0) == bw.force(state, 0.1)
    # The validated methods refuse what the array-level functions would not check.
    with pytest.raises(ValueError, match="state must have shape"):
        bw.state_force(np.zeros(3), 0.1, 1.0)
    with pytest.raises(ValueError, match="current"):
        bw.state_force(np.zeros(4), 0.1, 3.0)
    with pytest.raises(ValueError, match="force"):
        bw.state_current(np.nan, 0.1, np.zeros(4))


def test_blocks_accept_any_model_that_implements_the_protocol():
    d, inv = mr_damper(HeatedBingham()), damper_inverse(HeatedBingham())
    assert d.state_labels == ["w", "theta"] and d.damper_model.state_names == ("w", "theta")
    # The inverse keeps its own copy of the state and reads the current it needs.
    assert inv.input_labels == ["F_desired", "v_rel", "i"] and inv.state_labels == ["w", "theta"]
    duck = mr_damper(DuckBingham())
    assert duck.nstates == 0
    f = duck.outfcn(0.0, np.zeros((0, 3)), np.array([[0.1, -0.1, 0.0], [1.0, 2.0, 5.0]]), {})
    np.testing.assert_allclose(f[0], DuckBingham().force_xp(None, np.array([0.1, -0.1, 0.0]),
                                                             np.array([1.0, 2.0, 2.0])))
    # A model written with numpy only says so; the engines then run it on numpy.
    numpy_only = type("NumpyBingham", (DuckBingham,), {"array_api": False})()
    assert block_info(mr_damper(numpy_only)).array_api is False
    assert block_info(duck).array_api is True
    with pytest.raises(TypeError, match="lacks force_xp"):
        mr_damper(object())
    with pytest.raises(TypeError, match="branch"):
        mr_damper(HeatedBingham(), branch=AccelerationBranch())


# -- a user's model in closed loops ---------------------------------------

@pytest.mark.parametrize("engine", ["python-control", "numpy",
                                    pytest.param("jax", marks=pytest.mark.jax)])
@pytest.mark.slow
def test_a_users_model_runs_in_the_closed_loop(engine):
    model = HeatedBingham()
    loop = closed_loop(skyhook(4000.0), damper=model)
    resp = simulate(loop, ROAD, 0.4, engine=engine)
    f, fd, i, v = (np.asarray(resp.outputs[s]) for s in ("F_MR", "F_desired", "i", "v_rel"))
    damper, copy = _states(resp, "damper", model.state_names), _states(resp, "inverse",
                                                                       model.state_names)
    # The damper block gives the model's force; the coil heats enough that an
    # inverse without the current (or without its state) would be 15 % off.
    np.testing.assert_allclose(f, model.state_force(damper, v, i), rtol=1e-10, atol=1e-8)
    assert damper[1].max() > 1.2
    # The inverse's copy of the state follows the damper's, so where the
    # current is not clipped the damper gives exactly the desired force ...
    np.testing.assert_allclose(copy, damper, rtol=1e-9, atol=1e-12)
    free = (i > 1e-6) & (i < model.i_max - 1e-6)
    assert free.sum() > 100
    assert np.max(np.abs(f - fd)[free]) < 1e-6
    # ... and this road asks for more than the damper has, and for less.
    assert np.count_nonzero(i == 0.0) > 10 and np.count_nonzero(i == model.i_max) > 10


@pytest.mark.slow
def test_a_static_users_model_and_a_current_controller():
    # No states (the inverse has none either); a duck-typed class.
    resp = simulate(closed_loop(skyhook(6000.0), damper=DuckBingham()), ROAD, 0.4,
                    engine="numpy")
    f, fd, i = (np.asarray(resp.outputs[s]) for s in ("F_MR", "F_desired", "i"))
    free = (i > 1e-6) & (i < 2.0 - 1e-6)
    assert free.sum() > 100 and np.max(np.abs(f - fd)[free]) < 1e-6
    # A current controller needs no inverse.
    on_off_loop = closed_loop(mrcontrol.controllers.skyhook_on_off(), damper=HeatedBingham())
    on_off = simulate(on_off_loop, ROAD, 0.4, engine="numpy")
    assert "inverse" not in [s.name for s in closed_loop(mrcontrol.controllers.skyhook_on_off(),
                                                         damper=HeatedBingham()).syslist]
    assert np.ptp(on_off.outputs["i"]) == 2.0


def test_closed_loop_pairs_a_damper_only_with_its_own_inverse():
    class NoInverse(DamperModel):
        i_max = 2.0

        def force_xp(self, state, velocity, current):
            return (500.0 + 1000.0 * current) * velocity

    with pytest.raises(ValueError, match="damper: .*offers no inverse"):
        closed_loop(skyhook(), damper=NoInverse())
    # a current law: fine
    closed_loop(mrcontrol.controllers.skyhook_on_off(), damper=NoInverse())
    # A damper block without a model cannot be paired silently ...
    plain = control.nlsys(None, lambda t, x, u, p: [1000.0 * u[0]], inputs=["v_rel", "i"],
                          outputs=["F_MR"], name="damper")
    with pytest.raises(ValueError, match="carries no damper model"):
        closed_loop(skyhook(), damper=plain)
    # ... unless the inverse is named; a block of mr_damper carries its model.
    closed_loop(skyhook(), damper=plain, inverse_model=ChoiPolynomialDamper())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loop = closed_loop(skyhook(), damper=mr_damper(SpencerBoucWen()))
    assert {"inverse_x", "inverse_y", "inverse_z", "inverse_u"} <= set(loop.state_labels)
    with pytest.raises(ValueError, match="branch applies"):
        closed_loop(skyhook(), damper=SpencerBoucWen(), branch=AccelerationBranch())


# -- the Bouc-Wen inverse -------------------------------------------------

def _spencer_cases(n=400, seed=5):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.02, 0.02, n)
    state = np.vstack([x, x - rng.uniform(-2e-3, 2e-3, n), rng.uniform(-6.4e-3, 6.4e-3, n),
                       rng.uniform(0.0, 2.25, n)])
    return state, rng.uniform(-0.5, 0.5, n)


def _force_at_voltage(model, state, velocity, voltage):
    return model.force(np.vstack([state[:3], np.broadcast_to(voltage, state[3].shape)]),
                       velocity)


def test_bouc_wen_inverse_round_trip_and_clipping():
    model = SpencerBoucWen()
    state, v = _spencer_cases()
    grid = np.linspace(0.0, 2.25, 2001)[:, None]
    forces = np.array([_force_at_voltage(model, state, v, u) for u in grid[:, 0]])
    low, high = forces.min(axis=0), forces.max(axis=0)
    # Reachable forces come back exactly, at the voltage the coil settles to.
    wanted = low + np.random.default_rng(1).uniform(0.02, 0.98, v.size) * (high - low)
    i = model.state_current(wanted, v, state)
    assert np.all((i >= 0.0) & (i <= model.i_max))
    back = _force_at_voltage(model, state, v, model.command_voltage(i))
    np.testing.assert_allclose(back, wanted, rtol=1e-9, atol=1e-6)
    # Unreachable ones: the nearest achievable force, at a bound of the current
    # wherever the force is monotone in the voltage (every case here).
    monotone = np.all(np.diff(forces, axis=0) >= 0, axis=0) | \
        np.all(np.diff(forces, axis=0) <= 0, axis=0)
    assert monotone.mean() > 0.95
    for request, nearest in ((high + 500.0, high), (low - 500.0, low)):
        i = model.state_current(request, v, state)
        back = _force_at_voltage(model, state, v, model.command_voltage(i))
        assert np.all(np.abs(back - request) <= np.abs(nearest - request) + 1e-6)
        assert np.all(np.isin(i[monotone], [0.0, model.i_max]))
    # One batch or one case at a time, numpy or JAX: the same currents.
    single = [float(model.current_xp(500.0, v[k], state[:, k])) for k in range(20)]
    np.testing.assert_allclose(model.current_xp(np.full(20, 500.0), v[:20], state[:, :20]),
                               single, rtol=1e-12, atol=1e-12)
    jax = pytest.importorskip("jax")
    with jax.enable_x64(True):                   # as the JAX engine computes
        traced = jax.jit(model.current_xp)(jax.numpy.full(20, 500.0), v[:20], state[:, :20])
        np.testing.assert_allclose(np.asarray(traced), single, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_bouc_wen_loop_tracks_the_force_better_with_its_own_inverse():
    # 10 mm bump and its settling, skyhook (a force law), on the python-control
    # engine (LSODA: the Bouc-Wen state is stiff), twice: slow, so run with
    # pytest -m slow. Tolerances looser than BOUC_WEN_SOLVER_SETTINGS keep it
    # quicker; the comparison is of 2x.
    model = SpencerBoucWen()
    settings = {**mrcontrol.damper.BOUC_WEN_SOLVER_SETTINGS,
                "solve_ivp_kwargs": {"rtol": 1e-4, "atol": 1e-7}}
    road, error = mrcontrol.bump(0.01, 2.0, 10.0, 0.01), {}
    for label, inverse in (("own", None), ("choi", ChoiPolynomialDamper())):
        resp = simulate(closed_loop(skyhook(), damper=model, inverse_model=inverse), road, 0.3,
                        **settings)
        f, fd, v, i_cmd = (np.asarray(resp.outputs[s])
                           for s in ("F_MR", "F_desired", "v_rel", "i_cmd"))
        state = _states(resp, "damper", model.state_names)
        ends = [_force_at_voltage(model, state, v, u) for u in (0.0, 2.25)]
        nearest = np.clip(fd, np.minimum(*ends), np.maximum(*ends))
        # The command, once the coil settles on it, gives the nearest force ...
        commanded = _force_at_voltage(model, state, v, model.command_voltage(i_cmd))
        excess = np.abs(commanded - fd) - np.abs(nearest - fd)
        error[label] = np.sqrt(np.mean((f - nearest) ** 2)), excess.max()
        if label == "own":
            # The inverse's copy of the state follows the same equations in the
            # same LSODA run; stiff z-steps amplify rounding to about 2e-8 m
            # (measured), below the solver's atol (1e-7), the resolution of both.
            np.testing.assert_allclose(_states(resp, "inverse", model.state_names), state,
                                       rtol=1e-6, atol=settings["solve_ivp_kwargs"]["atol"])
    assert error["own"][1] < 1e-6 and error["choi"][1] > 100.0
    # ... and the damper force follows the desired force (within what the
    # damper can give) twice as closely; the coil filter (1/eta = 5 ms)
    # is what remains: measured 44 N against 85 N RMS.
    assert error["own"][0] < 0.7 * error["choi"][0]

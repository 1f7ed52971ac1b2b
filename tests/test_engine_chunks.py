"""Chunks of a batch: their sizes, and the JAX engine running them concurrently."""

import threading

import numpy as np
import pytest

import mrcontrol
from mrcontrol.engine import batch as batch_module
from mrcontrol.engine import prepare as prep

LOOP = mrcontrol.closed_loop(mrcontrol.skyhook(4000.0), damper=mrcontrol.paper.paper_damper())
ROAD = mrcontrol.step(0.05, 0.1)


@pytest.mark.parametrize("n, parallel, expected", [
    (1000, 1, [(0, 1000)]),                        # one chunk up to the largest
    (1000, 2, [(0, 500), (500, 1000)]),            # one per worker
    (100, 2, [(0, 100)]),                          # too small to split (64 per chunk)
    (3000, 2, [(0, 1000), (1000, 2000), (2000, 3000)]),   # balanced below the largest
    (1, 2, [(0, 1)]),
])
def test_chunk_sizes(n, parallel, expected):
    chunks, size = prep._chunks(n, False, 10, 1024, parallel)
    assert chunks == expected
    assert size == max(stop - start for start, stop in chunks)


def _batch(n, monkeypatch, count):
    monkeypatch.setitem(mrcontrol.config.defaults, "engine.jax_workers", count)
    monkeypatch.setattr(prep, "_PARALLEL_MIN", 2)
    gains = np.linspace(1000.0, 5000.0, n)
    return mrcontrol.simulate_batch(LOOP, ROAD, 0.2, engine="jax", outputs=["a_p", "x_p"],
                                    params={"controller_c_sky": gains})


@pytest.mark.jax
def test_concurrent_chunks_equal_one_chunk(monkeypatch):
    calls = []
    run = prep.run_problem

    def spy(spec, run_chunk):
        def counted(problem):
            calls.append((problem.size, threading.current_thread() is threading.main_thread()))
            return run_chunk(problem)
        return run(spec, counted)

    one = _batch(7, monkeypatch, 1)
    monkeypatch.setattr(batch_module, "run_problem", spy)
    split = _batch(7, monkeypatch, 3)
    # 7 scenarios: three chunks (one padded), on the pool's threads
    assert calls == [(3, False)] * 3
    # the same arithmetic on other shapes: equal to rounding
    np.testing.assert_allclose(split.outputs, one.outputs, rtol=1e-12, atol=1e-15)
    assert split.outputs.shape == (2, 7, 201)


@pytest.mark.jax
def test_an_error_in_a_concurrent_chunk_reaches_the_caller(monkeypatch):
    monkeypatch.setitem(mrcontrol.config.defaults, "engine.jax_workers", 2)
    monkeypatch.setattr(prep, "_PARALLEL_MIN", 1)
    spec = prep.prepare(LOOP, ROAD, 0.05, n=4, engine="jax")

    def run(problem):
        run.seen.append(problem)
        if len(run.seen) == 2:                      # the second of two chunks
            raise RuntimeError("chunk failed")
        return np.zeros((1, problem.size, 51)), None

    run.seen = []
    with pytest.raises(RuntimeError, match="chunk failed"):
        prep.run_problem(spec, run)


# -- the default fixed step ---------------------------------------------------------------

def _step(system, dt=None):
    return prep.default_step(system, dt)


def test_the_default_step_is_one_millisecond_or_what_a_block_declares():
    from mrcontrol.damper import AccelerationBranch

    assert mrcontrol.config.defaults["engine.step"] == 1e-3
    assert _step(mrcontrol.paper_closed_loop()) == 1e-3
    on_off_step = mrcontrol.controllers.ON_OFF_STEP
    assert _step(mrcontrol.closed_loop(mrcontrol.controllers.skyhook_on_off())) == on_off_step
    assert _step(mrcontrol.closed_loop(mrcontrol.add_controller())) == on_off_step
    assert _step(mrcontrol.closed_loop(mrcontrol.sh_add())) == mrcontrol.controllers.SH_ADD_STEP
    # first-order lags declare their time constant: the branch filter (in the
    # damper and in the inverse), a lagged driver, fast sensors, the PID's filter
    fast = mrcontrol.damper.mr_damper(branch=AccelerationBranch(tau=2.5e-4))
    assert _step(mrcontrol.mr_quarter_car(damper=fast)) == 2.5e-4
    assert _step(mrcontrol.damper.damper_inverse(branch=AccelerationBranch(tau=3e-4))) == 3e-4
    assert _step(mrcontrol.damper.current_driver(time_constant=4e-4)) == 4e-4
    assert _step(mrcontrol.loop.sensors(["v_s"], bandwidth=1000.0)) == pytest.approx(
        1 / (2000 * np.pi))
    assert _step(mrcontrol.pid_controller(derivative_tau=6e-4)) == 6e-4


@pytest.mark.parametrize("dt, step", [(1e-3, 1e-3), (2e-3, 1e-3), (7e-4, 7e-4),
                                      (2.5e-3, 2.5e-3 / 3), (5e-4, 5e-4)])
def test_the_default_step_divides_the_output_period(dt, step):
    assert _step(mrcontrol.paper_closed_loop(), dt) == pytest.approx(step, rel=1e-12)
    response = mrcontrol.simulate(LOOP, ROAD, 0.05, dt=dt, engine="numpy")
    assert np.isfinite(response.outputs).all()


@pytest.mark.slow
def test_a_stiff_filter_is_stable_without_a_step_argument():
    # tau = 0.25 ms: RK4 at 1 ms is unstable there (-h / tau = -4, beyond RK4's
    # -2.79): the branch state grows 5x per step (measured 5e68 after 0.1 s),
    # which the bounded branch weight hides from the motion (x_s off by only
    # 0.26 %). At the declared step the state stays in python-control's range
    # (peak 1.313 against 1.314 m/s) and x_s within 3e-4 of its peak (measured).
    from mrcontrol.damper import AccelerationBranch

    car = mrcontrol.mr_quarter_car(damper=mrcontrol.damper.mr_damper(
        branch=AccelerationBranch(tau=2.5e-4)))
    kwargs = {"inputs": {"i_cmd": 1.0}}
    # (LSODA, a stiff solver, at rtol 1e-6: within 6e-6 of x_s at rtol 1e-8)
    reference = mrcontrol.simulate(car, ROAD, 0.2, engine="python-control",
                                   solve_ivp_method="LSODA",
                                   solve_ivp_kwargs={"rtol": 1e-6, "atol": 1e-10}, **kwargs)
    fast = mrcontrol.simulate(car, ROAD, 0.2, engine="numpy", **kwargs)
    unstable = mrcontrol.simulate(car, ROAD, 0.2, engine="numpy", step=1e-3, **kwargs)
    assert np.abs(unstable.states[-1]).max() > 1e10
    assert np.abs(fast.states[-1]).max() < 1.01 * np.abs(reference.states[-1]).max()
    scale = np.abs(reference.outputs["x_s"]).max()
    assert np.abs(fast.outputs["x_s"] - reference.outputs["x_s"]).max() < 1e-3 * scale


def test_a_damper_model_declares_a_bad_max_step():
    class Bad(mrcontrol.damper.DamperModel):
        """A viscous model that declares a negative step."""

        i_max, max_step = 2.0, -1.0

        def derivative_xp(self, state, velocity, current):
            return state

        def force_xp(self, state, velocity, current):
            return 1000.0 * (1.0 + current) * velocity

    with pytest.raises(ValueError, match="max_step"):
        mrcontrol.damper.mr_damper(Bad())


def test_the_worker_count_follows_its_environment_variable(monkeypatch):
    config = mrcontrol.config
    monkeypatch.setenv(config.WORKERS_VARIABLE, "3")
    assert config.jax_workers() == 3
    for bad in ("0", "-1", "two", "1.5"):
        monkeypatch.setenv(config.WORKERS_VARIABLE, bad)
        with pytest.raises(ValueError, match="MRCONTROL_JAX_WORKERS"):
            config.jax_workers()
    monkeypatch.delenv(config.WORKERS_VARIABLE)
    assert config.jax_workers() >= 1
    monkeypatch.setitem(config.defaults, "engine.jax_workers", 2)
    monkeypatch.setenv(config.WORKERS_VARIABLE, "3")
    assert config.jax_workers() == 2                # a set default wins over the variable


def test_set_defaults_checks_and_reset_restores():
    config = mrcontrol.config
    try:
        config.set_defaults("engine", step=5e-4, jax_chunk=256)
        assert config.defaults["engine.step"] == 5e-4
        assert mrcontrol.engine.prepare.default_step(mrcontrol.quarter_car()) == 5e-4
        with pytest.raises(ValueError, match="step must be a finite number > 0"):
            config.set_defaults("engine", step=-1.0)
        with pytest.raises(ValueError, match="unknown default 'stepp'.*step, max_result_bytes"):
            config.set_defaults("engine", stepp=1e-3)
        with pytest.raises(ValueError, match="module must be one of 'engine'"):
            config.set_defaults("enigne", step=1e-3)
        assert config.defaults["engine.step"] == 5e-4     # a refused call changes nothing
    finally:
        config.reset_defaults()
    assert config.defaults["engine.step"] == 1e-3 and config.defaults["engine.jax_chunk"] == 1024


# -- the rows layout, with each block's outputs stored once per evaluation ----------------

@pytest.mark.jax
@pytest.mark.parametrize("sample_time", [None, 1e-3])
def test_the_rows_layout_computes_what_the_numpy_engine_does(sample_time):
    # from backends.ROWS_FROM scenarios on, JAX carries the state as rows and stores
    # each block's outputs through a conditional (make_functions(materialize=True))
    from mrcontrol.engine.backends import ROWS_FROM

    n = ROWS_FROM + 3
    loop = mrcontrol.paper_closed_loop(sample_time=sample_time)
    params = {"plant_m_s": np.linspace(300.0, 400.0, n),
              "controller_force_scale": np.linspace(1000.0, 2000.0, n)}
    runs = [mrcontrol.simulate_batch(loop, ROAD, 0.2, engine=engine, params=params,
                                     outputs=["a_p", "x_p", "F_MR"])
            for engine in ("numpy", "jax")]
    # the same arithmetic in two namespaces: equal to rounding
    np.testing.assert_allclose(runs[1].outputs, runs[0].outputs, rtol=1e-9, atol=1e-9)


@pytest.mark.jax
def test_stored_outputs_are_nan_only_at_a_time_that_is_not_finite():
    import jax.numpy as jnp

    from mrcontrol.engine.core import _stored_outputs

    stored = _stored_outputs(jnp)
    out = [jnp.arange(3.0), 2.0]
    kept = stored(jnp.asarray(0.5), out)
    np.testing.assert_array_equal(kept[0], out[0])
    assert float(kept[1]) == 2.0
    assert np.isnan(np.asarray(stored(jnp.asarray(np.inf), out)[0])).all()

"""Chunks of a batch: their sizes, and the JAX engine running them concurrently."""

import threading

import numpy as np
import pytest

import mrcontrol
from mrcontrol import batch as batch_module
from mrcontrol.engine import prepare as prep

jax = pytest.importorskip("jax")

LOOP = mrcontrol.closed_loop(mrcontrol.skyhook(4000.0), damper=mrcontrol.paper_damper())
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
    monkeypatch.setattr(prep, "workers", lambda: count)
    monkeypatch.setattr(prep, "_PARALLEL_MIN", 2)
    gains = np.linspace(1000.0, 5000.0, n)
    return mrcontrol.simulate_batch(LOOP, ROAD, 0.2, engine="jax", outputs=["a_p", "x_p"],
                                    params={"controller_c_sky": gains})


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


def test_an_error_in_a_concurrent_chunk_reaches_the_caller(monkeypatch):
    monkeypatch.setattr(prep, "workers", lambda: 2)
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

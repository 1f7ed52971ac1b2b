"""What the engines' results and JAX's fusion cost: the figures quoted in docs/engine.rst.

Prints, for the paper's fuzzy loop on the paper's step,

* the elementwise operations (on arrays of one chunk's width) in the
  compiled JAX loop of one chunk of a 1,024-scenario batch, and its fused
  loops of over 100 of them (each computes the fuzzy controller; the
  right-hand side is traced twice, for the first stage and for the loop over
  the other three), with each block's
  outputs stored once per evaluation (``materialize``, the rows layout's
  default) and without, and the warm time of that one chunk for 1 s on
  this thread, scaled to 4 s, per scenario; and the same at N = 1 (the
  stacked layout, whose default is without);
* how long python-control's ``TimeResponseData`` takes to copy a JAX result
  of 10,000 scenarios of 4 s (four outputs every 1 ms, 1.3 GB), in three
  calls, which the engines' responses no longer do.

    python benchmarks/engine_costs.py            # about a minute
"""

from __future__ import annotations

import re
import time

import control
import numpy as np

import mrcontrol
from mrcontrol.engine import backends
from mrcontrol.engine import prepare as prep

METRICS = ["a_p", "a_s", "x_p", "seat_travel"]


def _best(function, repeat=3):
    function()
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def _chunk(n):
    """The first chunk's problem of an n-scenario batch of 1 s."""
    params = {"plant_m_s": np.linspace(300.0, 400.0, n),
              "controller_force_scale": np.linspace(750.0, 2250.0, n)}
    spec = prep.prepare(mrcontrol.paper_closed_loop(), mrcontrol.paper_step(), 1.0, n=n,
                        params=params, outputs=METRICS, engine="jax")
    return next(iter(prep.problems(spec)))[2]


def fusion(rounds=5):
    import jax

    for n in (1024, 1):
        problem = _chunk(n)
        layout = backends._layout(problem.graph, problem.size)
        with jax.enable_x64(True):
            args = backends.jax_arguments(problem)
            variants = {}
            for materialize in (True, False):
                fn = jax.jit(backends.jax_function(problem.graph, problem.rows, False, layout,
                                                   materialize=materialize,
                                                   solver=problem.solver))
                text = fn.lower(*args).compile().as_text()
                count = ""
                if problem.size > 1:
                    wide = rf"= (?:f64|pred)\[{problem.size}\]"
                    ops = len(re.findall(wide, text))
                    # fused loops of over 100 operations: each holds the fuzzy controller
                    big = sum(len(re.findall(wide, c)) > 100
                              for c in re.split(r"\n(?=%fused_computation)", text))
                    count = f"{ops:5d} elementwise operations, {big} fused loops of > 100, "
                jax.block_until_ready(fn(*args))
                variants[materialize] = [fn, count, float("inf")]
            for _ in range(rounds):             # the two in turn: the same load for both
                for variant in variants.values():
                    start = time.perf_counter()
                    jax.block_until_ready(variant[0](*args))
                    variant[2] = min(variant[2], time.perf_counter() - start)
        for materialize, (_, count, seconds) in variants.items():
            print(f"JAX, {layout:7s} layout, chunk of {problem.size:4d} (N = {n}), block "
                  f"outputs {'stored' if materialize else 'fused  '}: {count}"
                  f"{4e3 * seconds / problem.size:7.3f} ms per scenario of 4 s "
                  f"(best of {rounds}, taken in turn)", flush=True)


def results():
    n = 10000
    params = {"plant_m_s": np.linspace(300.0, 400.0, n),
              "controller_force_scale": np.linspace(750.0, 2250.0, n)}
    batch = mrcontrol.simulate_batch(mrcontrol.paper_closed_loop(), mrcontrol.paper_step(),
                                     4.0, params=params, outputs=METRICS, engine="jax")
    y = batch.y
    copies = []
    for _ in range(3):
        start = time.perf_counter()
        control.TimeResponseData(batch.time, y, output_labels=METRICS, multi_trace=True,
                                 issiso=False, trace_labels=batch.trace_labels)
        copies.append(time.perf_counter() - start)
    print(f"TimeResponseData of a JAX result of {y.nbytes / 1e9:.2f} GB ({n} scenarios of "
          f"4 s, {len(METRICS)} outputs), which it copies: "
          + ", ".join(f"{c:.2f}" for c in copies) + " s in three calls")


def main():
    fusion()
    results()


if __name__ == "__main__":
    main()

"""Tuning by differential evolution against SLSQP with autodiff gradients, in one run.

On the paper's car and step (``mrcontrol.paper.tune_for_paper``'s setup: paper damper,
4 s at its 0.5 ms step, comfort objective with travel and tyre load held to the
passive car's),
it tunes the continuous skyhook gain and the paper-structure fuzzy scales with
both methods and prints time, the parameters found and the objective. A last
pair of rows tunes the fuzzy scales robustly: the mean objective over ISO 8608
class C roads at 20 m/s (4 s, 1 ms step), each with its own draw of the body
mass. Every row starts with JAX's compilation caches cleared
(``jax.clear_caches()``), so each pays for all it compiles (the passive
baseline, the simulations or the gradient, the final evaluation) and none
profits from a row before it. It takes a few minutes.

    python benchmarks/bench_tune.py
    python benchmarks/bench_tune.py --roads 16   # more roads in the robust rows (8)
    python benchmarks/bench_tune.py --write      # and docs/_generated/bench_tune.rst
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np
from doc_tables import add_write_option, command, rst_table, write

import mrcontrol


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--roads", type=int, default=8,
                        help="ISO 8608 class C roads of the robust rows")
    add_write_option(parser, "bench_tune.rst")
    args = parser.parse_args(argv)
    table = []
    print(f"{'design':14s} {'method':24s} {'time s':>7s} {'objective':>10s}  parameters")
    rng = np.random.default_rng(0)
    robust = {"road": [mrcontrol.iso8608_road("C", 20.0, 90.0, seed=s)
                       for s in range(args.roads)],
              "draws": {"plant_m_s": rng.uniform(300.0, 400.0, args.roads)}}
    setups = [(name, factory, bounds, {"road": mrcontrol.paper_step(),
                                       "step": mrcontrol.paper.TUNING_STEP})
              for name, (factory, bounds) in mrcontrol.paper.TUNING_SETUPS.items()
              if name != "sh_add"]
    factory, bounds = mrcontrol.paper.TUNING_SETUPS["fuzzy"]
    setups.append((f"fuzzy, {args.roads} roads", factory, bounds, robust))
    for name, factory, bounds, scenario in setups:
        for method, options in (("differential_evolution",
                                 {"maxiter": 8 if len(bounds) == 1 else 10, "popsize": 6}),
                                ("gradient", {"maxiter": 30})):
            jax.clear_caches()
            start = time.perf_counter()
            result = mrcontrol.tune(factory(), bounds, duration=mrcontrol.paper.PAPER_DURATION,
                                    damper=mrcontrol.paper.paper_damper(),
                                    method=method, seed=0, **scenario, **options)
            cost = time.perf_counter() - start
            values = ", ".join(f"{k} = {v:.4g}" for k, v in result.parameters.items())
            print(f"{name:14s} {method:24s} {cost:7.1f} {result.objective:10.4f}  {values}",
                  flush=True)
            table.append([name, method, f"{cost:.1f}", f"{result.objective:.4f}", values])
    if args.write:
        write("bench_tune.rst",
              rst_table(["design", "method", "time s", "objective", "parameters"], table),
              command("bench_tune.py", argv))


if __name__ == "__main__":
    main()

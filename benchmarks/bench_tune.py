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
profits from a row before it. A last line prints how much the fuzzy gradient
design's objective moves at half the step: the objective's discretisation
error, the size of the gradient method's stopping tolerance. It takes about a
minute.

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


def objective(controller, step):
    """``tune``'s default objective of ``controller`` on the paper's step at ``step``."""
    names = ("rms:a_p", "rms:suspension_travel", "rms:tyre_force")
    road, duration = mrcontrol.paper_step(), mrcontrol.paper.PAPER_DURATION
    passive = mrcontrol.simulate_batch(mrcontrol.closed_loop(None), road, duration, step=step)
    response = mrcontrol.simulate_batch(
        mrcontrol.closed_loop(controller, damper=mrcontrol.paper.paper_damper()), road,
        duration, step=step)
    value, _ = mrcontrol.studies.tuning_objective(
        response, {k: mrcontrol.evaluate_metric(passive, k) for k in names})
    return float(value[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--roads", type=int, default=8,
                        help="ISO 8608 class C roads of the robust rows")
    add_write_option(parser, "bench_tune.rst")
    args = parser.parse_args(argv)
    table = []
    print(f"{'design':14s} {'method':24s} {'time s':>7s} {'iter':>5s} {'evals':>6s} "
          f"{'objective':>10s}  parameters")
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
            # iterations: generations or SLSQP iterations; evaluations: batched
            # simulations (one per generation, and the first) or gradients
            found = result.optimizer
            evaluations = found.nfev
            print(f"{name:14s} {method:24s} {cost:7.1f} {found.nit:5d} {evaluations:6d} "
                  f"{result.objective:10.4f}  {values}", flush=True)
            table.append([name, method, f"{cost:.1f}", str(found.nit), str(evaluations),
                          f"{result.objective:.4f}", values])
            if name == "fuzzy" and method == "gradient":
                design = factory(**result.parameters)
                shift = (objective(design, mrcontrol.paper.TUNING_STEP / 2)
                         - objective(design, mrcontrol.paper.TUNING_STEP))
    if args.write:
        write("bench_tune.rst",
              rst_table(["design", "method", "time s", "iterations", "evaluations",
                         "objective", "parameters"], table),
              command("bench_tune.py", argv))
    print(f"the fuzzy gradient design's objective at half the step: {shift:+.1e} "
          "(the objective's discretisation error, of which the gradient method's stopping "
          "tolerance is the size)")


if __name__ == "__main__":
    main()

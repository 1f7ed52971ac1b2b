"""Tuning by differential evolution against L-BFGS-B with autodiff gradients, in one run.

On the paper's car and step (``mrcontrol.paper.tune_for_paper``'s setup: paper damper,
4 s at its 0.5 ms step, comfort objective with travel and tyre load held to the
passive car's),
it tunes the continuous skyhook gain and the paper-structure fuzzy scales with
both methods and prints time, the parameters found and the objective.

    python benchmarks/bench_tune.py
"""

from __future__ import annotations

import time

import mrcontrol


def main():
    print(f"{'design':8s} {'method':24s} {'time s':>7s} {'objective':>10s}  parameters")
    for name, (factory, bounds) in mrcontrol.paper.TUNING_SETUPS.items():
        if name == "sh_add":
            continue
        for method, options in (("differential_evolution",
                                 {"maxiter": 8 if len(bounds) == 1 else 10, "popsize": 6}),
                                ("gradient", {"maxiter": 30})):
            start = time.perf_counter()
            result = mrcontrol.tune(factory(), bounds, mrcontrol.paper_step(),
                                    mrcontrol.paper.PAPER_DURATION, damper=mrcontrol.paper.paper_damper(),
                                    method=method, seed=0,
                                    step=mrcontrol.paper.TUNING_STEP, **options)
            cost = time.perf_counter() - start
            values = ", ".join(f"{k} = {v:.4g}" for k, v in result.parameters.items())
            print(f"{name:8s} {method:24s} {cost:7.1f} {result.objective:10.4f}  {values}",
                  flush=True)


if __name__ == "__main__":
    main()

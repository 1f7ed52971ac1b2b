"""Stiff-model benchmark: the Bouc-Wen closed loop on the default engine against LSODA.

The skyhook loop through Spencer's modified Bouc-Wen damper
(``closed_loop(skyhook(), damper=SpencerBoucWen())``), 4 s of the paper's
step and of its bump, run

- on the default engine (JAX where installed, else numpy) with no step and
  no solver given: the model declares ``z`` stiff, so the engine integrates
  the loop by the linearly implicit ROS3 scheme at the model's
  ``max_step`` (0.5 ms); the first run compiles, the time is the best of
  ``--repeat`` warm runs;
- on the python-control engine with :data:`BOUC_WEN_SOLVER_SETTINGS`
  (scipy's LSODA, rtol 1e-6, atol 1e-9), the reference, once per road.

It prints both times, their ratio and the relative error of every Table-3
metric (:data:`mrcontrol.paper.table.PAPER_METRICS`) against the reference.
Goals: every error within 0.5 %, the default engine at least 50 times faster.
Both are measured in the same run; on a busy machine the ratio measures the load
as much as the engines.

    python benchmarks/bench_stiff.py                 # step and bump, 4 s (about 2 min)
    python benchmarks/bench_stiff.py --engine numpy  # the numpy engine instead
    python benchmarks/bench_stiff.py --duration 1 --roads step
"""

from __future__ import annotations

import argparse
import time

import mrcontrol
from mrcontrol.damper import BOUC_WEN_SOLVER_SETTINGS, SpencerBoucWen
from mrcontrol.paper.scenario import paper_bump, paper_step
from mrcontrol.paper.table import PAPER_METRICS, paper_metrics

ROADS = {"step": paper_step, "bump": paper_bump}


def _timed(function):
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def run(road_name, duration, engine, repeat):
    """Times (s) and metrics of one road on the engine and on the reference."""
    loop = mrcontrol.closed_loop(mrcontrol.skyhook(), damper=SpencerBoucWen())
    road = ROADS[road_name]()
    response, first = _timed(lambda: mrcontrol.simulate(loop, road, duration, engine=engine))
    warm = min(_timed(lambda: mrcontrol.simulate(loop, road, duration, engine=engine))[1]
               for _ in range(repeat))
    reference, slow = _timed(lambda: mrcontrol.simulate(loop, road, duration,
                                                        **BOUC_WEN_SOLVER_SETTINGS))
    return {"engine": response.engine, "first": first, "warm": warm, "reference": slow,
            "metrics": paper_metrics(response), "expected": paper_metrics(reference)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time (s)")
    parser.add_argument("--roads", nargs="+", choices=sorted(ROADS), default=["step", "bump"])
    parser.add_argument("--engine", choices=["jax", "numpy"], default=None,
                        help="default: the default engine (JAX where installed)")
    parser.add_argument("--repeat", type=int, default=3, help="warm runs (best taken)")
    args = parser.parse_args(argv)
    worst = 0.0
    for name in args.roads:
        r = run(name, args.duration, args.engine, args.repeat)
        print(f"{name}, {args.duration:g} s: {r['engine']} engine {r['warm']:.3f} s warm "
              f"({r['first']:.2f} s first run, compiling if not yet); python-control "
              f"LSODA {r['reference']:.2f} s; ratio {r['reference'] / r['warm']:.0f}x")
        for metric in PAPER_METRICS:
            error = 100.0 * (r["metrics"][metric] / r["expected"][metric] - 1.0)
            worst = max(worst, abs(error))
            print(f"  {metric:16s} {r['metrics'][metric]:.6g}  reference "
                  f"{r['expected'][metric]:.6g}  error {error:+.3f} %")
    print(f"largest metric error {worst:.3f} % (goal 0.5 %)")


if __name__ == "__main__":
    main()

"""Comfort benchmark: 1,000 random roads of 20 s, simulated and reduced, against 60 s.

The goal of issue 10: 1,000 scenarios of 20 s on ISO 8608 class C roads at
20 m/s (one seed each), the paper's fuzzy loop
(:func:`mrcontrol.paper_closed_loop`), simulated in one
:func:`mrcontrol.simulate_batch` call that records only ``a_p`` and
``tyre_force`` at 1 ms, and reduced to the seat's ``a_w`` and VDV (ISO 2631-1
Wk) and the tyre-load ratio, in under 60 s. It prints the time of each phase
(roads, simulation with compilation, reduction), the total against the goal,
and a summary of the values.

    python benchmarks/bench_comfort.py              # the goal: n = 1000, 20 s
    python benchmarks/bench_comfort.py --n 50       # a quick check
    python benchmarks/bench_comfort.py --sample-time 1e-3   # the ECU at 1 kHz

With ``--sample-time`` the loop's controller and inverse model run as a
sampled ECU (:func:`mrcontrol.closed_loop` ``sample_time=``, zero-order hold),
which is not the continuous loop of the goal but the way a car runs it.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mrcontrol

GOAL_S = 60.0
METRICS = ("a_w", "vdv", "tyre_load_ratio")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000, help="scenarios (default 1000)")
    parser.add_argument("--duration", type=float, default=20.0, help="seconds (default 20)")
    parser.add_argument("--road-class", default="C")
    parser.add_argument("--speed", type=float, default=20.0, help="m/s (default 20)")
    parser.add_argument("--engine", default=None, choices=["numpy", "jax"])
    parser.add_argument("--sample-time", type=float, default=None,
                        help="sample the controller (s), e.g. 1e-3; default continuous")
    args = parser.parse_args(argv)
    if args.n < 1:
        parser.error("--n must be >= 1")
    loop = mrcontrol.paper_closed_loop(sample_time=args.sample_time)
    ecu = "continuous" if args.sample_time is None else \
        f"sampled at {1 / args.sample_time:g} Hz"
    print(f"{args.n} scenarios of {args.duration:g} s, ISO 8608 class {args.road_class} at "
          f"{args.speed:g} m/s, the paper's fuzzy loop ({ecu}); engines available: "
          f"{', '.join(mrcontrol.engine.available_engines())}")

    start = time.perf_counter()
    roads = [mrcontrol.iso8608_road(args.road_class, args.speed, args.speed * args.duration,
                                    seed=seed) for seed in range(args.n)]
    for road in roads:
        road(0.0)                           # builds each profile's grid now
    t_roads = time.perf_counter() - start

    start = time.perf_counter()
    batch = mrcontrol.simulate_batch(loop, roads, args.duration, outputs=["a_p", "tyre_force"],
                                     dt=1e-3, engine=args.engine)
    t_sim = time.perf_counter() - start

    start = time.perf_counter()
    values = mrcontrol.evaluate_metrics(batch, METRICS)
    t_reduce = time.perf_counter() - start

    total = t_roads + t_sim + t_reduce
    print(f"engine: {batch.engine}")
    print(f"{'roads':28s} {t_roads:8.2f} s")
    print(f"{'simulation (with compiling)':28s} {t_sim:8.2f} s  "
          f"({1e3 * t_sim / args.n:.2f} ms per scenario)")
    print(f"{'reduction (a_w, VDV, tyre)':28s} {t_reduce:8.2f} s")
    verdict = "meets" if total < GOAL_S else "misses"
    goal = f"{verdict} the {GOAL_S:g} s goal" if args.n == 1000 and args.duration == 20.0 \
        else f"the {GOAL_S:g} s goal is for --n 1000 --duration 20"
    if args.sample_time is not None:
        goal += " (the goal's loop is the continuous one)"
    print(f"{'total':28s} {total:8.2f} s  {goal}")
    for name in METRICS:
        v = np.atleast_1d(values[name])
        print(f"  {name:16s} mean {v.mean():.4g}  min {v.min():.4g}  max {v.max():.4g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Optimum benchmark: the clairvoyant semi-active optimum on the paper's step, against 60 s.

The goal of issue 22: :func:`mrcontrol.optimal_current` on the paper's step
(0.1 m at 0.5 s, 4 s, the seat's Wk-weighted ``a_w``) with 4,000 current
values (``sample_time`` 1 ms) converges in under 60 s, compilation and the
starts (0 A, 2 A, skyhook, the fuzzy controller) included. It prints the
phases (until the first L-BFGS-B iteration: the starts' simulations and the
compilation; the iterations; the active bound), the metric against the
passive car and the starts, and the total against the goal.

    python benchmarks/bench_optimum.py                    # the goal
    python benchmarks/bench_optimum.py --maxiter 40       # a quick check
    python benchmarks/bench_optimum.py --no-active        # without the active bound
"""

from __future__ import annotations

import argparse
import time

import mrcontrol

GOAL_S = 60.0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0)
    parser.add_argument("--sample-time", type=float, default=1e-3)
    parser.add_argument("--maxiter", type=int, default=150)
    parser.add_argument("--metric", default="a_w")
    parser.add_argument("--no-active", action="store_true")
    args = parser.parse_args(argv)
    began = time.perf_counter()
    best = mrcontrol.optimal_current(
        mrcontrol.mr_quarter_car(), mrcontrol.paper_step(), args.duration, metric=args.metric,
        sample_time=args.sample_time, maxiter=args.maxiter, active=not args.no_active)
    total = time.perf_counter() - began
    history = best.history
    first = float(history["seconds"].iloc[0]) if len(history) else float("nan")
    last = float(history["seconds"].iloc[-1]) if len(history) else float("nan")
    final = float(history["objective"].iloc[-1]) if len(history) else float("nan")
    # the iteration from which the objective stays within 1e-4 of its final value
    settled = history.index[(history["objective"] - final).abs() > 1e-4 * abs(final)]
    settled = int(settled[-1]) + 1 if len(settled) else 0
    print(f"{best.current.size} current values, metric {best.metric_name}, "
          f"{len(history)} iterations ({best.message})")
    print(f"  starts and compilation  {first:7.1f} s")
    print(f"  iterations              {last - first:7.1f} s "
          f"({(last - first) / max(len(history) - 1, 1):.3f} s each; within 1e-4 of the "
          f"final objective from iteration {settled}, {history['seconds'].iloc[settled]:.1f} s)"
          if len(history) else "")
    print(f"  active bound and result {total - last:7.1f} s")
    print(f"total {total:.1f} s (goal {GOAL_S:.0f} s: {'met' if total < GOAL_S else 'missed'})")
    print(f"passive {best.passive:.4f}, optimum {best.metric:.4f} (from {best.start}), "
          f"active bound {best.active_bound.value if best.active_bound else float('nan'):.4f}")
    for name, value in best.starts.items():
        print(f"  start {name:10s} {value:.4f}")


if __name__ == "__main__":
    main()

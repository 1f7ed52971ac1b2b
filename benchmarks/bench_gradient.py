"""Cost of ``metric_gradient`` against the forward simulation of the same loop, in one run.

On the paper's fuzzy loop (paper damper, the fuzzy controller's three scales
differentiated, comfort metric ``rms:a_p``):

- the paper's step, 4 s: first call (compilation included) and warm call of
  ``simulate`` and of ``metric_gradient`` in each mode;
- a 20 s gradient on an ISO 8608 class C road: the growth of the process's
  peak memory (its resident set);
- the mean over ISO 8608 class C roads at 20 m/s, 4 s: warm ``simulate_batch``
  against the warm gradient of the mean metric.

Timings are the best of three warm calls (one in reverse mode); compare the ratios within one run
(the absolute figures depend on the machine and its load).

    python benchmarks/bench_gradient.py               # 256 roads, a few minutes
    python benchmarks/bench_gradient.py --roads 64    # quicker
    python benchmarks/bench_gradient.py --write       # and docs/_generated/bench_gradient.rst
"""

from __future__ import annotations

import argparse
import resource
import time

from doc_tables import add_write_option, command, rst_table, write

import mrcontrol
from mrcontrol.paper import TUNING_SETUPS, paper_damper

__all__ = ["main"]

SCALES = {"controller_vs_scale": 0.3, "controller_vrel_scale": 1.0,
          "controller_force_scale": 3000.0}


def _first_and_warm(call, repeats=3):
    start = time.perf_counter()
    call()
    first = time.perf_counter() - start
    warm = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        warm.append(time.perf_counter() - start)
    return first, min(warm)


def _peak_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--roads", type=int, default=256, help="ISO 8608 class C roads")
    add_write_option(parser, "bench_gradient.rst")
    args = parser.parse_args(argv)
    loop = mrcontrol.closed_loop(TUNING_SETUPS["fuzzy"][0](), damper=paper_damper())
    step = mrcontrol.paper_step()
    table = []

    def row(case, what, first, warm, reference, memory=""):
        ratio = f"{warm / reference:.1f}" if reference and warm else ""
        warm = f"{warm:.3f}" if warm else ""
        print(f"{case:28s} {what:28s} {first:>8s} {warm:>8s} {ratio:>6s} {memory:>8s}",
              flush=True)
        table.append([case, what, first, warm, ratio, memory])

    print(f"{'case':28s} {'call':28s} {'first s':>8s} {'warm s':>8s} {'x fwd':>6s} "
          f"{'peak MiB':>8s}")
    first, forward = _first_and_warm(lambda: mrcontrol.simulate(loop, step, 4.0,
                                                                engine="jax"))
    row("paper step, 4 s", "simulate", f"{first:.2f}", forward, None)
    for mode in ("forward", "reverse"):
        first, warm = _first_and_warm(lambda mode=mode: mrcontrol.metric_gradient(
            loop, step, 4.0, params=SCALES, mode=mode), 3 if mode == "forward" else 1)
        row("paper step, 4 s", f"metric_gradient ({mode})", f"{first:.2f}", warm, forward)

    long_road = [mrcontrol.iso8608_road("C", 20.0, 20.0 * 21.0, seed=0)]
    for mode in ("forward", "reverse"):
        before = _peak_mib()
        start = time.perf_counter()
        mrcontrol.metric_gradient(loop, long_road, 20.0, params=SCALES, mode=mode)
        cost = time.perf_counter() - start
        grown = _peak_mib() - before
        row("ISO-C road, 20 s", f"metric_gradient ({mode})", f"{cost:.2f}", None, None,
            f"+{grown:.0f}")
    roads = [mrcontrol.iso8608_road("C", 20.0, 20.0 * 4.5, seed=s) for s in range(args.roads)]
    case = f"{args.roads} ISO-C roads, 4 s"
    _, batch = _first_and_warm(lambda: mrcontrol.simulate_batch(loop, roads, 4.0,
                                                                outputs=["a_p"], engine="jax"))
    row(case, "simulate_batch", "", batch, None)
    for mode in ("forward", "reverse"):
        _, warm = _first_and_warm(lambda mode=mode: mrcontrol.metric_gradient(
            loop, roads, 4.0, params=SCALES, mode=mode), 3 if mode == "forward" else 1)
        row(case, f"mean gradient ({mode})", "", warm, batch)

    if args.write:
        write("bench_gradient.rst",
              rst_table(["case", "call", "first s", "warm s", "x forward",
                         "peak memory MiB"], table),
              command("bench_gradient.py", argv))


if __name__ == "__main__":
    main()

"""Engine benchmark: seconds per scenario against the python-control path, in one run.

For the paper's fuzzy loop and a skyhook loop (paper damper, 4 s on the
paper's step), it times

* the python-control engine (adaptive RK45 at the default tolerances), the
  anchor, at N = 1;
* the numpy and JAX engines at N = 1, 100 and 10,000 scenarios, for the
  continuous loops and the same loops with the ECU sampled at 1 kHz
  (``sample_time=1e-3``, against the continuous anchor), each
  scenario with its own body mass and controller gain (the JAX figures warm:
  the best of ``--repeat`` calls after a first call whose time, compilation
  included, is printed too; the best, as :mod:`timeit` advises, because this
  shared machine's other load only ever adds time);

and prints seconds per scenario, the speed-up over the anchor, and the
largest relative difference of the four Table-3 metrics between each engine
and the anchor (on the scenario with the nominal parameters).

    python benchmarks/bench_engine.py                 # N = 1, 100, 10000
    python benchmarks/bench_engine.py --sizes 1 100   # quicker
    python benchmarks/bench_engine.py --engines jax   # skip numpy
    python benchmarks/bench_engine.py --write         # and docs/_generated/bench_engine.rst
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from doc_tables import add_write_option, command, rst_table, write

import mrcontrol
from mrcontrol.config import jax_workers

METRICS = ("a_p", "a_s", "x_p", "seat_travel")


def _loops(sampled):
    damper = mrcontrol.paper.paper_damper()
    loops = {
        "paper fuzzy": (mrcontrol.paper_closed_loop(), "controller_force_scale", 1500.0),
        "skyhook": (mrcontrol.closed_loop(mrcontrol.skyhook(4000.0), damper=damper),
                    "controller_c_sky", 4000.0),
    }
    if sampled:
        # The same loops with the ECU (controller, inverse) sampled at 1 kHz; their
        # anchor is still the continuous loop on python-control, so the metric
        # difference includes the effect of the hold itself.
        loops["fuzzy 1 kHz"] = (mrcontrol.paper_closed_loop(sample_time=1e-3),
                                "controller_force_scale", 1500.0)
        loops["skyhook 1 kHz"] = (mrcontrol.closed_loop(mrcontrol.skyhook(4000.0),
                                                        damper=damper, sample_time=1e-3),
                                  "controller_c_sky", 4000.0)
    return loops


def _metrics(response, trace=None):
    values = [mrcontrol.rms(response, name) for name in METRICS]
    return np.array([v if trace is None else np.atleast_1d(v)[trace] for v in values])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 100, 10000])
    parser.add_argument("--engines", nargs="+", default=["numpy", "jax"],
                        choices=["numpy", "jax"])
    parser.add_argument("--numpy-max", type=int, default=10000,
                        help="largest N run on the numpy engine")
    parser.add_argument("--no-sampled", action="store_true",
                        help="skip the loops with a controller sampled at 1 kHz")
    parser.add_argument("--repeat", type=int, default=3,
                        help="warm JAX calls timed per row; the best is printed (default 3)")
    add_write_option(parser, "bench_engine.rst")
    args = parser.parse_args(argv)
    road, duration = mrcontrol.paper_step(), mrcontrol.paper.PAPER_DURATION
    step_ms = 1e3 * mrcontrol.config.defaults['engine.step']
    setting = (f"engines available: {', '.join(mrcontrol.engine.available_engines())}; default "
               f"step {step_ms:g} ms; JAX chunks on {jax_workers()} threads; "
               f"warm JAX: best of {max(1, args.repeat)}")
    print(setting)
    table = []
    print(f"{'loop':13s} {'engine':15s} {'N':>6s} {'first s':>9s} {'s/scenario':>11s} "
          f"{'speed-up':>9s} {'max metric diff':>16s}")
    anchors = {}
    for label, (loop, gain_key, gain) in _loops(not args.no_sampled).items():
        continuous = label.split(" 1 kHz")[0].replace("fuzzy", "paper fuzzy") \
            if "1 kHz" in label else label
        if continuous not in anchors:
            start = time.perf_counter()
            anchor = mrcontrol.simulate(loop, road, duration, engine="python-control")
            anchors[continuous] = (time.perf_counter() - start, _metrics(anchor))
            print(f"{label:13s} {'python-control':15s} {1:6d} {anchors[continuous][0]:9.3f} "
                  f"{anchors[continuous][0]:11.4f} {1.0:9.1f} {0.0:16.2e}")
            table.append([label, "python-control", 1, f"{anchors[continuous][0]:.3f}",
                          f"{anchors[continuous][0]:.4f}", "1.0", f"{0.0:.2e}"])
        anchor_cost, reference = anchors[continuous]
        for engine in args.engines:
            for n in args.sizes:
                if engine == "numpy" and n > args.numpy_max:
                    continue
                masses = np.linspace(300.0, 400.0, n) if n > 1 else np.array([350.0])
                gains = np.linspace(0.5, 1.5, n) * gain if n > 1 else np.array([gain])
                nominal = int(np.argmin(np.abs(masses - 350.0) + np.abs(gains - gain)))
                masses[nominal], gains[nominal] = 350.0, gain
                params = {"plant_m_s": masses, gain_key: gains}
                start = time.perf_counter()
                batch = mrcontrol.simulate_batch(loop, road, duration, engine=engine,
                                                 params=params, outputs=list(METRICS))
                first = time.perf_counter() - start
                cost = first
                if engine == "jax":
                    costs = []
                    for _ in range(max(1, args.repeat)):
                        start = time.perf_counter()
                        batch = mrcontrol.simulate_batch(loop, road, duration, engine=engine,
                                                         params=params, outputs=list(METRICS))
                        costs.append(time.perf_counter() - start)
                    cost = min(costs)
                per = cost / n
                diff = np.max(np.abs(_metrics(batch, nominal) - reference) / reference)
                print(f"{label:13s} {engine:15s} {n:6d} {first:9.3f} {per:11.6f} "
                      f"{anchor_cost / per:9.1f} {diff:16.2e}", flush=True)
                table.append([label, engine, n, f"{first:.3f}", f"{per:.6f}",
                              f"{anchor_cost / per:.1f}", f"{diff:.2e}"])
    if args.write:
        header = ["loop", "engine", "N", "first s", "s/scenario", "speed-up", "max metric diff"]
        write("bench_engine.rst", f"{setting}.\n\n{rst_table(header, table)}",
              command("bench_engine.py", argv))


if __name__ == "__main__":
    main()

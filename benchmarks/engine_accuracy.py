"""Accuracy of the fixed-step engines: Table-3 metrics against python-control at rtol 1e-8.

For every controller of :data:`mrcontrol.CONTROLLERS` (paper damper) on the
paper's step and bump, it simulates 4 s with the python-control engine at
``rtol = 1e-8`` (the reference) and with the JAX engine (or numpy where JAX
is missing) at its default step (1 ms, or the finer step a controller
declares), and prints the relative difference
of the four Table-3 RMS metrics, and the largest of all.

It then simulates the paper's fuzzy loop on four class-C ISO 8608 roads
(20 s at 20 m/s) at the default step and at 0.5 and 0.25 ms, and prints
the largest relative difference of the ISO 2631 measures (``a_w``, VDV,
tyre-load ratio) against the 0.25 ms run.

    python benchmarks/engine_accuracy.py              # every controller, ~15 min
    python benchmarks/engine_accuracy.py skyhook add  # some of them
    python benchmarks/engine_accuracy.py --step 1e-3  # every law at one fixed step
    python benchmarks/engine_accuracy.py --write      # and docs/_generated/engine_accuracy.rst

``--write`` writes, per controller, its step and the largest difference of the
four metrics on each road, with the ISO 2631 line, for ``docs/engine.rst``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from doc_tables import add_write_option, command, rst_table, write

import mrcontrol
from mrcontrol.engine.prepare import default_step

METRICS = ("a_p", "a_s", "x_p", "seat_travel")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="controllers (default: all)")
    parser.add_argument("--step", type=float, default=None,
                        help="fixed step (s) for every law instead of its default")
    add_write_option(parser, "engine_accuracy.rst")
    args = parser.parse_args(argv)
    names = args.names or sorted(mrcontrol.CONTROLLERS)
    roads = {"step": mrcontrol.paper_step(), "bump": mrcontrol.paper_bump()}
    worst = 0.0
    table = []
    print(f"{'controller':16s} {'road':5s} " + " ".join(f"{m:>12s}" for m in METRICS))
    for name in names:
        loop = mrcontrol.closed_loop(mrcontrol.make_controller(name),
                                     damper=mrcontrol.paper.paper_damper())
        row = [name, _step_label(args.step or default_step(loop))]
        for road_name, road in roads.items():
            reference = mrcontrol.simulate(loop, road, 4.0, engine="python-control",
                                           solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10})
            fast = mrcontrol.simulate(loop, road, 4.0, step=args.step)
            diffs = [abs(mrcontrol.rms(fast, m) / mrcontrol.rms(reference, m) - 1)
                     for m in METRICS]
            worst = max(worst, *diffs)
            row.append(f"{100 * max(diffs):.3f} %")
            print(f"{name:16s} {road_name:5s} " + " ".join(f"{100 * d:11.4f}%" for d in diffs),
                  f"({fast.engine})", flush=True)
        table.append(row)
    print(f"largest difference: {100 * worst:.4f} % (goal: 0.5 %)")
    comfort, line = _comfort() if args.step is None else (0.0, "")
    if args.write:
        text = rst_table(["controller", "step", *(f"{r} road" for r in roads)], table)
        write("engine_accuracy.rst" if args.step is None else "engine_accuracy_fixed_step.rst",
              text + (f"\n\n{line}" if line else ""), command("engine_accuracy.py", argv))
    return 0 if np.isfinite(worst) and np.isfinite(comfort) else 1


def _step_label(step):
    return f"{1e3 * step:g} ms" if step >= 1e-4 else f"{1e6 * step:.0f} us"


def _comfort():
    loop = mrcontrol.paper_closed_loop()
    roads = [mrcontrol.iso8608_road("C", 20.0, 400.0, seed=seed) for seed in range(4)]
    measures = ("a_w", "vdv", "tyre_load_ratio")
    values = {}
    for step in (2.5e-4, 5e-4, None):
        batch = mrcontrol.simulate_batch(loop, roads, 20.0, outputs=["a_p", "tyre_force"],
                                         step=step)
        table = mrcontrol.evaluate_metrics(batch, measures)
        values[step] = np.array([np.asarray(table[m]) for m in measures])
    reference = values[2.5e-4]
    for step, label in ((5e-4, "0.5 ms"), (None, "default")):
        worst = np.max(np.abs(values[step] / reference - 1))
        line = (f"ISO 2631 measures, 4 class-C roads of 20 s, {label} step against 0.25 ms: "
                f"largest difference {worst:.1e}")
        print(line)
    return worst, line


if __name__ == "__main__":
    sys.exit(main())

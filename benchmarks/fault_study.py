"""Fault study: every fault x every controller, with the fail-safe, on a step and a rough road.

Every controller of :data:`mrcontrol.CONTROLLERS` (the passive car aside: it
has no sensors, driver or MR damper) is wired with the paper's damper
(:func:`mrcontrol.paper.paper_damper`) and the default fail-safe
(:func:`mrcontrol.failsafe`), once fault-free and once with each fault of
:data:`FAULTS`, and simulated on the paper's step (:func:`mrcontrol.paper_step`)
and on an ISO 8608 class C road (:func:`mrcontrol.iso8608_road`, 20 m/s,
seed 0), both roads in one :func:`mrcontrol.simulate_batch` call. Each run
must stay bounded (the engines refuse a non-finite response; the script
also checks the travel and the tyre force against :data:`BOUNDS`). It
prints, for each road and each metric of :data:`METRICS`, the fault-free
value and the change (%) under each fault, as reStructuredText tables
(``--write`` also writes them to ``docs/_generated/fault_study.rst``, which
``docs/reliability.rst`` includes), and how long the fail-safe was engaged.

Sensor faults act on one signal the controller reads (:func:`fault_signal`):
``v_s`` where it reads it, else its first input; controllers that read no
sensor (constant currents) get the current-path faults only. Switched faults
start at :data:`FAULT_START` (before the step at 0.5 s) and last to the end.

    python benchmarks/fault_study.py                       # all, 4 s, ~10 min
    python benchmarks/fault_study.py --controllers skyhook,fuzzy --duration 1
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from doc_tables import add_write_option, command, write

import mrcontrol
from mrcontrol.loop import faults

__all__ = ["FAULT_START", "SCALES", "FAULTS", "METRICS", "BOUNDS", "fault_signal",
           "study_roads", "run_controller", "run_study", "format_tables", "main"]

#: Start (s) of every switched fault: healthy at rest, faulty through the step.
FAULT_START = 0.25

#: Fault magnitude by the unit of the faulted signal: noise RMS, bias, and
#: drift per second. About 10-50 % of the signal's RMS on the paper's step.
SCALES = {"m/s": 0.05, "m/s^2": 0.5, "m": 0.005, "N": 200.0}

#: The faults: label -> (site, factory(signal, scale)). The current-path
#: faults ignore both arguments.
FAULTS = {
    "noise": ("sensor", lambda s, a: faults.sensor_noise(s, a, bandwidth=100.0, seed=0)),
    "bias": ("sensor", lambda s, a: faults.sensor_bias(s, a)),
    "drift": ("sensor", lambda s, a: faults.sensor_drift(s, a, t_start=FAULT_START)),
    "drop NaN": ("sensor", lambda s, a: faults.sensor_dropout(s, FAULT_START, mode="nan")),
    "drop hold": ("sensor", lambda s, a: faults.sensor_dropout(s, FAULT_START, mode="hold")),
    "delay": ("sensor", lambda s, a: faults.sensor_delay(s, 0.02)),
    "stuck 0A": ("current", lambda s, a: faults.driver_stuck(0.0, FAULT_START)),
    "stuck 2A": ("current", lambda s, a: faults.driver_stuck(2.0, FAULT_START)),
    "slow coil": ("current", lambda s, a: faults.slow_coil(0.05)),
    "MR lost": ("current", lambda s, a: faults.mr_effect_lost(FAULT_START)),
}

#: Metrics of :func:`mrcontrol.evaluate_metric`, with a short label and format.
METRICS = {
    "rms:a_p": ("seat acceleration RMS (m/s^2)", "{:.3f}"),
    "peak:suspension_travel": ("suspension travel peak (mm)", "{:.1f}"),
    "tyre_load_ratio": ("tyre load ratio (RMS dynamic / static load)", "{:.4f}"),
}

#: A response is bounded if these peaks stay below the limits (besides
#: finite everywhere): suspension travel (m) and dynamic tyre force (N).
BOUNDS = {"suspension_travel": 0.5, "tyre_force": 1e5}

_OUTPUTS = ["a_p", "suspension_travel", "tyre_force", "failsafe_active"]


def fault_signal(controller):
    """The sensor signal the sensor faults act on, or ``None`` if it reads none."""
    reads = controller.input_labels
    if not reads:
        return None
    return "v_s" if "v_s" in reads else reads[0]


def study_roads(duration):
    """``{name: road}``: the paper's step and an ISO 8608 class C road."""
    length = max(100.0, 20.0 * duration)
    return {"paper step": mrcontrol.paper_step(),
            "ISO 8608 C": mrcontrol.iso8608_road("C", 20.0, length, seed=0)}


def _metrics(response, duration):
    """``{metric: values per road}``, the fail-safe's engaged time (s) per road."""
    values = {name: np.atleast_1d(mrcontrol.evaluate_metric(response, name))
              for name in METRICS}
    values["peak:suspension_travel"] = 1e3 * values["peak:suspension_travel"]
    for signal, limit in BOUNDS.items():
        peak = np.atleast_1d(mrcontrol.peak(response, signal))
        if not np.all(peak < limit):
            raise RuntimeError(f"{signal} reached {peak.max():.4g}, beyond {limit:g}")
    engaged = np.mean(response.outputs[_OUTPUTS.index("failsafe_active")], axis=-1) * duration
    return values, engaged


def run_controller(name, duration, *, engine=None):
    """Every run of one controller: ``{fault label or "fault-free": (metrics, engaged)}``."""
    controller = mrcontrol.make_controller(name)
    signal = fault_signal(controller)
    roads = list(study_roads(duration).values())
    results = {}
    for label, (site, factory) in {"fault-free": (None, None), **FAULTS}.items():
        if site == "sensor" and signal is None:
            continue
        fault = [] if factory is None else [factory(
            signal, SCALES[mrcontrol.model.SIGNAL_DESCRIPTIONS[signal][1]] if signal else 0.0)]
        loop = mrcontrol.closed_loop(controller, damper=mrcontrol.paper.paper_damper(),
                                     faults=fault, failsafe=mrcontrol.failsafe())
        try:
            response = mrcontrol.simulate_batch(loop, roads, duration, engine=engine,
                                                outputs=_OUTPUTS)
            results[label] = _metrics(response, duration)
        except (ValueError, RuntimeError) as error:
            raise RuntimeError(f"{name} with fault {label!r}: {error}") from error
    return results


def run_study(names, duration, *, engine=None, progress=None):
    """``{controller: run_controller(...)}`` for every name."""
    study = {}
    for name in names:
        start = time.perf_counter()
        study[name] = run_controller(name, duration, engine=engine)
        if progress is not None:
            print(f"  {name}: {time.perf_counter() - start:.1f} s", file=progress, flush=True)
    return study


def _rst_table(header, rows):
    widths = [max(len(str(r[k])) for r in [header, *rows]) for k in range(len(header))]
    rule = "  ".join("=" * w for w in widths)
    line = lambda cells: "  ".join(  # noqa: E731
        f"{c:<{w}}" if k == 0 else f"{c:>{w}}" for k, (c, w) in enumerate(zip(cells, widths)))
    return "\n".join([rule, line(header), rule, *map(line, rows), rule])


def format_tables(study, duration):
    """The study as text: per road and metric, fault-free value and change (%) by fault."""
    roads = list(study_roads(duration))
    labels = list(FAULTS)
    out = []
    for r, road in enumerate(roads):
        for metric, (title, fmt) in METRICS.items():
            rows = []
            for name, runs in study.items():
                base = runs["fault-free"][0][metric][r]
                cells = [name, fmt.format(base)]
                for label in labels:
                    if label not in runs:
                        cells.append("n/a")
                        continue
                    value = runs[label][0][metric][r]
                    cells.append(f"{100.0 * (value / base - 1.0):+.1f}")
                rows.append(cells)
            out.append(f"{road}: {title}; fault-free value, then change (%) under each fault\n")
            out.append(_rst_table(["controller", "fault-free", *labels], rows) + "\n")
    spans = {}                       # engaged time (s) of every run, by fault
    for runs in study.values():
        for label, (_, engaged) in runs.items():
            spans.setdefault(label, []).extend(engaged)
    active = [f"{label}: {min(t):.3f}-{max(t):.3f}" for label, t in spans.items()
              if max(t) > 0]
    out.append(f"fail-safe engaged (s of {duration:g} s): " + (", ".join(active) or "never"))
    return "\n".join(out)


def main(argv=None):
    """Run the study and print its tables; exit status 0, or 1 if a run was unbounded."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", default=None,
                        help="comma-separated names (default: all but passive)")
    parser.add_argument("--duration", type=float, default=4.0, help="simulated time (s)")
    parser.add_argument("--engine", default=None, help="simulation engine (default: fastest)")
    add_write_option(parser, "fault_study.rst")
    args = parser.parse_args(argv)
    names = [n for n in mrcontrol.CONTROLLERS if n != "passive"] if args.controllers is None \
        else [n.strip() for n in args.controllers.split(",") if n.strip()]
    start = time.perf_counter()
    print(f"fault study: {len(names)} controller(s) x {len(FAULTS)} faults, paper damper "
          f"{mrcontrol.paper.paper_damper()!r}, fail-safe {mrcontrol.failsafe().params}, "
          f"{args.duration:g} s, faults from t = {FAULT_START:g} s", file=sys.stderr)
    try:
        study = run_study(names, args.duration, engine=args.engine, progress=sys.stderr)
    except RuntimeError as error:
        print(f"unbounded or failed run: {error}", file=sys.stderr)
        return 1
    tables = format_tables(study, args.duration)
    print(tables)
    if args.write:
        write("fault_study.rst", tables, command("fault_study.py", argv))
    print(f"\n{sum(len(r) for r in study.values())} loops x 2 roads, every response bounded; "
          f"{time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

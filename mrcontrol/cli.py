"""Command-line interface: ``mrcontrol paper``, ``compare``, ``tune`` and ``study``.

Every argument and output path is checked before any simulation starts,
including the memory the results will need (the engines' guard,
``mrcontrol.config.defaults["engine.max_result_bytes"]``). A usage error is one
line on stderr, ``mrcontrol <command>: <message>``, and exit status 2; an
interrupt exits with 130. ``paper`` and ``compare`` print the damper and
the controller design they use before their table (on stderr with
``--json``, so that the JSON stays the only output). A warning is one line
on stderr, ``warning: <message>``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import tempfile
import warnings
from pathlib import Path

__all__ = ["main"]

#: Dampers of ``mrcontrol compare --damper``: ``"default"``, the default damper
#: of the Python API (``ChoiPolynomialDamper()``, which ``mrcontrol.compare``
#: and ``closed_loop`` use) and so of the CLI too; ``"paper"``,
#: ``mrcontrol.paper.paper_damper()``, which reproduces Table 3 (``mrcontrol paper``
#: always uses it); ``"viscous"``, the earlier name of ``"default"``.
DAMPERS = ("default", "paper", "viscous")

#: Formats of ``mrcontrol compare --output``, by suffix.
OUTPUT_FORMATS = (".csv", ".parquet", ".json")

#: ``mrcontrol compare --road`` names kept from before road descriptions: the
#: paper's roads (any other name is a study road, e.g. ``iso8608:C``).
_CLI_ROADS = {"step": "paper_step", "bump": "paper_bump"}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit status 2)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {_one_line(message)} (see {self.prog} --help)\n")


def _one_line(error):
    return " ".join(str(error).split())


def _check_output_directory(path, option):
    """``path`` as a writable directory, made now if missing; else a ``ValueError`` at once."""
    directory = Path(path)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"{option} {path}: exists and is not a directory")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):       # what permissions do not tell
            pass
    except OSError as error:
        verb = "cannot write into it" if directory.is_dir() else "cannot create it"
        raise ValueError(f"{option} {path}: {verb} ({error.strerror or error})") from None
    return directory


def _check_output_file(path, option):
    """``path`` as a file of :data:`OUTPUT_FORMATS` that can be written; else a ``ValueError``."""
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in OUTPUT_FORMATS:
        raise ValueError(f"{option} {path}: unknown format {suffix or '(no suffix)'!r}; the "
                         f"suffix picks it: {', '.join(OUTPUT_FORMATS)}")
    if suffix == ".parquet" and not any(importlib.util.find_spec(m)
                                        for m in ("pyarrow", "fastparquet")):
        raise ValueError(f"{option} {path}: Parquet needs pyarrow (pip install pyarrow)")
    if target.is_dir():
        raise ValueError(f"{option} {path}: is a directory")
    existed = target.exists()
    try:
        with open(target, "a"):                          # creates nothing that stays
            pass
    except OSError as error:
        raise ValueError(f"{option} {path}: cannot write it ({error.strerror or error})") \
            from None
    if not existed:
        target.unlink()
    return target


def _parse_seeds(text):
    """``"0-4"``, ``"3"`` or ``"0,2,5"`` as a list of seeds >= 0 (``ValueError`` otherwise)."""
    seeds = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            first = int(low)
            last = int(high) if dash else first
        except ValueError:
            first = last = -1
        if first < 0 or last < first:
            raise ValueError(f"--seeds {text!r}: give integers >= 0 as '0-4', '3' or '0,2,5'")
        seeds.extend(range(first, last + 1))
    return list(dict.fromkeys(seeds))


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """``warnings.showwarning`` of the command line: ``warning: <message>``, one line."""
    print(f"warning: {_one_line(message)}", file=sys.stderr if file is None else file)


def _check_runs(systems, road, duration, dt):
    """Check every simulation of a command (arguments, memory guard) before any runs."""
    from .engine.prepare import prepare

    for system in systems:
        try:
            prepare(system, road, duration, dt=dt, return_x=True)
        except OverflowError:
            raise ValueError(f"duration {duration!r} s gives more samples than any "
                             "simulation can hold") from None


def _design(controller):
    """``name=value`` pairs of a controller block's parameters (its design)."""
    if controller is None:
        return "no MR damper (the passive car, c_s only)"
    prefix = f"{controller.name}_"
    values = [f"{key[len(prefix):] if key.startswith(prefix) else key}={value:g}"
              for key, value in controller.params.items()]
    return ", ".join(values) or "no parameters"


def _print_setup(damper, controllers, to_stderr):
    """The damper and each controller's design, before the table."""
    stream = sys.stderr if to_stderr else sys.stdout
    print(f"damper: {damper!r}", file=stream)
    for name, controller in controllers.items():
        print(f"controller {name}: {_design(controller)}", file=stream)


def _simulate_roads(systems):
    from .engine.simulation import simulate
    from .paper.scenario import PAPER_DT, PAPER_DURATION, paper_bump, paper_step

    return {road_name: {label: simulate(system, road, PAPER_DURATION, dt=PAPER_DT)
                        for label, system in systems.items()}
            for road_name, road in (("step", paper_step()), ("bump", paper_bump()))}


def _write_plots(directory, runs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis.linear import plot_transmissibility, transmissibility
    from .analysis.plotting import plot_responses

    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for road_name, responses in runs.items():
        cplt = plot_responses(responses, ("x_r", "a_p", "x_p"),
                              title=f"Response to the paper's {road_name}")
        path = directory / f"{road_name}_response.png"
        cplt.figure.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(cplt.figure)
        written.append(path)
    cplt = plot_transmissibility(transmissibility())
    path = directory / "transmissibility.png"
    cplt.figure.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(cplt.figure)
    written.append(path)
    return written


def _paper(args):
    from .controllers.paper_fuzzy import paper_controller
    from .model.plant import quarter_car
    from .paper.scenario import paper_closed_loop, paper_damper
    from .paper.table import PAPER_TABLE3, paper_table, paper_table_json

    plots = _check_output_directory(args.plots, "--plots") if args.plots else None
    controller = paper_controller()
    semi_active = paper_closed_loop(controller, damper=paper_damper())
    _print_setup(paper_damper(), {"fuzzy (paper_controller)": controller}, args.json)
    if plots is not None:
        runs = _simulate_roads({"passive": quarter_car(), "fuzzy (semi-active)": semi_active})
        step = runs["step"]
        table = paper_table(responses={"passive": step["passive"],
                                       "semi_active": step["fuzzy (semi-active)"]})
    else:
        table = paper_table(semi_active)
    if args.json:
        print(json.dumps(paper_table_json(table), indent=2))
    else:
        print(table)
        printed = PAPER_TABLE3["improvement_percent"]
        print("paper's printed improvements (%): "
              + ", ".join(f"{k} {v:+.2f}" for k, v in printed.items()))
    if plots is not None:
        for path in _write_plots(plots, runs):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def _compare_road(args):
    """``(road or description, speed, seeds)`` of ``mrcontrol compare``, checked."""
    from .studies.builders import ROAD_KINDS, road_description

    description = road_description(_CLI_ROADS.get(args.road, args.road), "--road")
    kind = ROAD_KINDS.get(description.get("kind"))
    if kind is None:
        raise ValueError(f"--road {args.road!r}: unknown road kind; kinds are "
                         f"{', '.join(ROAD_KINDS)}")
    for option, value, applies in (("--speed", args.speed, kind.speed),
                                   ("--seeds", args.seeds, kind.random)):
        if value is not None and not applies:
            raise ValueError(f"{option}: --road {args.road} (kind {description['kind']!r}) "
                             f"takes no {option[2:]}")
    seeds = _parse_seeds(args.seeds or "0") if kind.random else [None]
    return description, args.speed, seeds


def _write_table(frame, path):
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame.to_csv(path, index=False)
    elif suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_json(path, orient="records", indent=2)


def _compare(args):
    from .controllers.registry import CONTROLLERS, make_controller
    from .damper.choi import ChoiPolynomialDamper
    from .loop.closedloop import closed_loop
    from .metrics.registry import get_metric
    from .paper.scenario import PAPER_DT, paper_damper
    from .studies.comparison import compare

    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    if not names:
        raise ValueError(f"--controllers {args.controllers!r}: no controller named; "
                         f"available controllers are {', '.join(CONTROLLERS)}")
    unknown = [n for n in names if n not in CONTROLLERS]
    if unknown:
        raise ValueError(f"unknown controller(s) {', '.join(unknown)}; available "
                         f"controllers are {', '.join(CONTROLLERS)}")
    names = list(dict.fromkeys(names))
    metrics = {}
    if args.metrics is not None:
        chosen = [n.strip() for n in args.metrics.split(",") if n.strip()]
        for name in chosen or [args.metrics]:        # an empty list names the empty name
            try:
                get_metric(name)
            except ValueError as error:
                raise ValueError(f"--metrics: {str(error).removeprefix('name: ')}") from None
        metrics = {"metrics": chosen}
    output = _check_output_file(args.output, "--output") if args.output else None
    if output is not None:
        import pandas as pd
    description, speed, seeds = _compare_road(args)
    damper = paper_damper() if args.damper == "paper" else ChoiPolynomialDamper()
    controllers = {name: make_controller(name) for name in names}
    if "passive" not in controllers:             # compare() adds the baseline
        controllers = {"passive": None, **controllers}
    from .studies.comparison_table import check_road_excites, described_road

    road, _ = described_road(description, speed, seeds[0])
    check_road_excites(road, args.duration, PAPER_DT)
    _check_runs([closed_loop(c, damper=damper) for c in controllers.values()], road,
                args.duration, PAPER_DT)
    _print_setup(damper, controllers, args.json)
    results = [compare(names, description, args.duration, dt=PAPER_DT, damper=damper,
                       engine=args.engine, speed=speed, seed=seed, **metrics)
               for seed in seeds]
    if args.json:
        print(results[0].to_json(indent=2) if len(results) == 1 else json.dumps(
            [{"seed": seed, **r.to_dict()} for seed, r in zip(seeds, results)], indent=2))
    else:
        for result in results:
            print(result)
    if output is not None:
        _write_table(pd.concat([r.to_pandas() for r in results], ignore_index=True), output)
        print(f"wrote {output}", file=sys.stderr)
    return 0


def _tune(args):
    from .paper.designs import TUNED_DESIGNS, tune_for_paper

    result = tune_for_paper(args.controller, seed=args.seed)
    report = {"controller": args.controller, "parameters": result.parameters,
              "rms_over_passive": result.ratios,
              "stored_design": TUNED_DESIGNS.get(args.controller)}
    print(json.dumps(report, indent=2))
    return 0


def _parser():
    from . import __version__
    from .controllers.registry import CONTROLLERS
    from .paper.designs import TUNING_SETUPS
    from .studies.builders import ROAD_KINDS
    from .studies.run import add_study_parser

    parser = _Parser(prog="mrcontrol",
                     description="Semi-active MR-damper suspensions on python-control.")
    parser.add_argument("--version", action="version", version=f"mrcontrol {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    paper = sub.add_parser("paper", help="reproduce the source paper's Table 3")
    paper.add_argument("--json", action="store_true", help="print the table as JSON")
    paper.add_argument("--plots", metavar="DIR", help="write PNG figures into DIR")
    paper.set_defaults(func=_paper)
    cmp = sub.add_parser("compare", help="compare controllers on one road")
    cmp.add_argument("--controllers", default=",".join(CONTROLLERS),
                     help="comma-separated names (default: all): " + ", ".join(CONTROLLERS))
    cmp.add_argument("--road", default="step",
                     help="'step' or 'bump' (the paper's, default 'step'), or a road of a "
                          "study: a kind (" + ", ".join(ROAD_KINDS) + "), 'iso8608:C' or "
                          "an ISO 8608 class ('C')")
    cmp.add_argument("--speed", type=float, help="speed (m/s) of a road driven at one "
                     "(iso8608, bump_train, ...; default 20)")
    cmp.add_argument("--seeds", metavar="SEEDS", help="seeds of a random road: '0-4', '3' or "
                     "'0,2,5' (default 0); one comparison each")
    cmp.add_argument("--duration", type=float, default=4.0, help="simulated time (s)")
    cmp.add_argument("--engine", choices=("numpy", "jax", "python-control"),
                     help="simulation engine (default: the fastest available)")
    cmp.add_argument("--damper", choices=DAMPERS, default="default",
                     help="'default' (or its earlier name 'viscous'): ChoiPolynomialDamper(), "
                          "as in mrcontrol.compare(); 'paper': the damper that reproduces "
                          "Table 3 (mrcontrol.paper.paper_damper())")
    cmp.add_argument("--metrics", metavar="NAMES",
                     help="comma-separated metric names of the registry (mrcontrol.METRICS), "
                          "e.g. 'rms:a_p,a_w,tyre_load_ratio'; default: those of "
                          "mrcontrol.compare()")
    cmp.add_argument("--json", action="store_true", help="print the table as JSON")
    cmp.add_argument("--output", metavar="FILE", help="write the tidy table (one row per "
                     "controller and seed) to FILE: .csv, .parquet or .json")
    cmp.set_defaults(func=_compare)
    tune = sub.add_parser("tune", help="tune a controller on the paper's car and step")
    tune.add_argument("controller", choices=sorted(TUNING_SETUPS))
    tune.add_argument("--seed", type=int, default=0)
    tune.set_defaults(func=_tune)
    add_study_parser(sub)                       # mrcontrol study SPEC.toml (studies.py)
    return parser


def main(argv=None):
    """Run the ``mrcontrol`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        Exit status: 0, 2 after a one-line usage error, 130 if interrupted.
    """
    args = _parser().parse_args(argv)
    try:
        with warnings.catch_warnings():          # restores showwarning afterwards
            warnings.showwarning = _show_warning
            return args.func(args)
    except (ValueError, TypeError, OSError) as error:
        print(f"mrcontrol {args.command}: {_one_line(error)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mrcontrol {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

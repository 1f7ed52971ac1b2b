"""Command-line interface: ``mrcontrol paper``, ``compare`` and ``tune``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["main"]


def _simulate_roads(systems):
    from .paper import PAPER_DT, PAPER_DURATION, paper_bump, paper_step
    from .simulation import simulate

    return {road_name: {label: simulate(system, road, PAPER_DURATION, dt=PAPER_DT)
                        for label, system in systems.items()}
            for road_name, road in (("step", paper_step()), ("bump", paper_bump()))}


def _write_plots(directory, runs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis import plot_transmissibility, transmissibility
    from .plotting import plot_responses

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for road_name, responses in runs.items():
        cplt = plot_responses(responses, ("x_r", "a_p", "x_p"),
                              title=f"Response to the paper's {road_name}")
        path = directory / f"{road_name}_response.png"
        cplt.figure.savefig(path, dpi=120)
        plt.close(cplt.figure)
        written.append(path)
    cplt = plot_transmissibility(transmissibility())
    path = directory / "transmissibility.png"
    cplt.figure.savefig(path, dpi=120)
    plt.close(cplt.figure)
    written.append(path)
    return written


def _paper(args):
    from .paper import PAPER_TABLE3, paper_closed_loop, paper_table, paper_table_json
    from .plant import quarter_car

    semi_active = paper_closed_loop()
    if args.plots:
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
    if args.plots:
        for path in _write_plots(args.plots, runs):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def _compare(args):
    from .comparison import compare
    from .controllers import CONTROLLERS
    from .paper import PAPER_DT, paper_bump, paper_damper, paper_step

    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONTROLLERS]
    if unknown:
        print(f"mrcontrol compare: unknown controller(s) {', '.join(unknown)}; available "
              f"controllers are {', '.join(CONTROLLERS)}", file=sys.stderr)
        return 2
    road = {"step": paper_step, "bump": paper_bump}[args.road]()
    result = compare(names, road, args.duration, dt=PAPER_DT, damper=paper_damper())
    print(result.to_json(indent=2) if args.json else result)
    return 0


def _tune(args):
    from .designs import TUNED_DESIGNS, tune_for_paper

    result = tune_for_paper(args.controller, seed=args.seed)
    report = {"controller": args.controller, "parameters": result.parameters,
              "rms_over_passive": result.ratios,
              "stored_design": TUNED_DESIGNS.get(args.controller)}
    print(json.dumps(report, indent=2))
    return 0


def main(argv=None):
    """Run the ``mrcontrol`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(
        prog="mrcontrol",
        description="Semi-active MR-damper suspensions on python-control.")
    sub = parser.add_subparsers(dest="command", required=True)
    paper = sub.add_parser("paper", help="reproduce the source paper's Table 3")
    paper.add_argument("--json", action="store_true", help="print the table as JSON")
    paper.add_argument("--plots", metavar="DIR", help="write PNG figures into DIR")
    paper.set_defaults(func=_paper)
    from .controllers import CONTROLLERS
    from .designs import TUNING_SETUPS

    cmp = sub.add_parser("compare", help="compare controllers on the paper's step or bump")
    cmp.add_argument("--controllers", default=",".join(CONTROLLERS),
                     help="comma-separated names (default: all): " + ", ".join(CONTROLLERS))
    cmp.add_argument("--road", choices=("step", "bump"), default="step")
    cmp.add_argument("--duration", type=float, default=4.0, help="simulated time (s)")
    cmp.add_argument("--json", action="store_true", help="print the table as JSON")
    cmp.set_defaults(func=_compare)
    tune = sub.add_parser("tune", help="tune a controller on the paper's car and step")
    tune.add_argument("controller", choices=sorted(TUNING_SETUPS))
    tune.add_argument("--seed", type=int, default=0)
    tune.set_defaults(func=_tune)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as error:
        print(f"mrcontrol {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

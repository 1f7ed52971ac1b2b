"""Command-line interface: ``mrcontrol paper``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["main"]


def _write_plots(directory, table_systems):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis import plot_transmissibility, transmissibility
    from .paper import PAPER_DT, PAPER_DURATION, paper_bump, paper_step
    from .plotting import plot_responses
    from .simulation import simulate

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for road_name, road in (("step", paper_step()), ("bump", paper_bump())):
        responses = {label: simulate(system, road, PAPER_DURATION, dt=PAPER_DT)
                     for label, system in table_systems.items()}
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
    table = paper_table(semi_active)
    if args.json:
        print(json.dumps(paper_table_json(table), indent=2))
    else:
        print(table)
        printed = PAPER_TABLE3["improvement_percent"]
        print("paper's printed improvements (%): "
              + ", ".join(f"{k} {v:+.2f}" for k, v in printed.items()))
    if args.plots:
        systems = {"passive": quarter_car(), "fuzzy (semi-active)": semi_active}
        for path in _write_plots(args.plots, systems):
            print(f"wrote {path}", file=sys.stderr)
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
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""Tables that the benchmark scripts write for the docs to include.

A benchmark run with ``--write`` writes its table to ``docs/_generated/<name>``
(committed); the pages under ``docs/`` include that file, so a refreshed
figure is a new run of the script, never a hand edit.
"""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

import numpy as np

__all__ = ["GENERATED", "add_write_option", "command", "machine", "rst_table", "write"]

#: Folder of the generated tables, included by the docs.
GENERATED = Path(__file__).resolve().parent.parent / "docs" / "_generated"


def add_write_option(parser, name):
    """Add ``--write`` to an :class:`argparse.ArgumentParser`: write the table for the docs."""
    parser.add_argument("--write", action="store_true",
                        help=f"also write the table to docs/_generated/{name}, which the docs "
                             "include")


def command(script, argv=None):
    """The command line that ran `script` with `argv` (``sys.argv[1:]`` when None)."""
    return " ".join(["python", f"benchmarks/{script}", *(sys.argv[1:] if argv is None else argv)])


def machine():
    """The machine a table was measured on, in words: CPU cores and library versions."""
    versions = [f"Python {platform.python_version()}", f"numpy {np.__version__}"]
    try:
        import jax
    except ImportError:
        pass
    else:
        versions.append(f"JAX {jax.__version__}")
    return (f"a machine with {os.cpu_count()} CPU cores "
            f"({platform.machine()}; {', '.join(versions)})")


def rst_table(header, rows):
    """A reStructuredText simple table; columns of numbers (with a unit or not) right-aligned."""
    rows = [[str(c) for c in row] for row in rows]
    header = [str(c) for c in header]
    widths = [max(len(r[k]) for r in [header, *rows]) for k in range(len(header))]
    numeric = [all(_is_number(r[k]) for r in rows) for k in range(len(header))]
    rule = "  ".join("=" * w for w in widths)

    def line(cells):
        return "  ".join(f"{c:>{w}}" if right else f"{c:<{w}}"
                         for c, w, right in zip(cells, widths, numeric)).rstrip()

    return "\n".join([rule, line(header), rule, *map(line, rows), rule])


def _is_number(cell):
    try:
        float(cell.split()[0])
    except (ValueError, IndexError):
        return False
    return True


def write(name, text, command):
    """Write `text` to ``docs/_generated/<name>`` under a line naming `command` and the machine."""
    GENERATED.mkdir(parents=True, exist_ok=True)
    path = GENERATED / name
    if path.suffix == ".rst":
        head = f"Printed by ``{command}`` on {machine()}.\n\n"
    else:
        head = f"Printed by {command} on {machine()}.\n"
    path.write_text(head + text.rstrip("\n") + "\n")
    print(f"wrote {path}")
    return path

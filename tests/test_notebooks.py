"""The notebooks are part of the docs, which execute them at every build.

The docs build (``sphinx-build -W``, run by ``.ci/run``) executes every notebook
with myst-nb and fails on a cell that raises, so a notebook cannot rot without
failing CI; these tests check that every notebook is on that path.
"""

import ast
import re
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).parent.parent
DOCS = ROOT / "docs"
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _conf():
    """The assignments of docs/conf.py whose values are literals."""
    values = {}
    for node in ast.parse((DOCS / "conf.py").read_text()).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            try:
                values[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    return values


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebook found under notebooks/"


def test_the_docs_build_executes_the_notebooks():
    conf = _conf()
    assert "myst_nb" in conf["extensions"]
    assert conf["nb_execution_mode"] in ("cache", "force")
    assert conf["nb_execution_raise_on_error"] is True


def test_the_docs_list_every_notebook():
    link = DOCS / "notebooks"
    assert link.resolve() == (ROOT / "notebooks").resolve()
    toctree = (DOCS / "notebooks.rst").read_text()
    assert re.search(r"^   notebooks/\*$", toctree, re.M), "docs/notebooks.rst lists no glob"
    assert "notebooks" in (DOCS / "index.rst").read_text().split()


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    # the docs show the outputs of executing it, so stored ones would only go stale
    notebook = nbformat.read(path, as_version=4)
    assert notebook.cells and notebook.cells[0].cell_type == "markdown"
    assert notebook.cells[0].source.startswith("# "), "the first cell is the page's title"
    stale = [k for k, cell in enumerate(notebook.cells)
             if cell.cell_type == "code" and (cell.outputs or cell.execution_count)]
    assert not stale, f"cells {stale} carry outputs; clear them before committing"
    # a backend chosen in the notebook (matplotlib.use("Agg")) drops its figures from the docs
    forced = [k for k, cell in enumerate(notebook.cells)
              if cell.cell_type == "code" and "matplotlib.use(" in cell.source]
    assert not forced, f"cells {forced} choose a matplotlib backend"

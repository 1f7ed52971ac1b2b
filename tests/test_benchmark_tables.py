"""The benchmark tables the docs include are written by the benchmark scripts."""

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
GENERATED = ROOT / "docs" / "_generated"
PAGES = {p.name: p.read_text() for p in (ROOT / "docs").glob("*.rst")}
SCRIPTS = {p.name: p.read_text() for p in (ROOT / "benchmarks").glob("*.py")}


def _doc_tables():
    spec = importlib.util.spec_from_file_location("doc_tables",
                                                  ROOT / "benchmarks" / "doc_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _written():
    """``{file name: script}`` of every ``write("<name>", ...)`` in benchmarks/."""
    return {name: script for script, text in SCRIPTS.items()
            for name in re.findall(r'\bwrite\(\s*"([\w.]+)"', text)}


@pytest.mark.parametrize("name", sorted(p.name for p in GENERATED.iterdir()))
def test_generated_file_is_written_by_a_script_and_included_by_a_page(name):
    assert name in _written(), f"no benchmark script writes docs/_generated/{name}"
    including = [page for page, text in PAGES.items()
                 if re.search(rf"^\.\. (literal)?include:: _generated/{re.escape(name)}$",
                              text, re.M)]
    assert including, f"no page under docs/ includes _generated/{name}"


@pytest.mark.parametrize("name", sorted(_written()))
def test_file_a_script_writes_is_committed(name):
    assert (GENERATED / name).is_file()


def test_rst_table_parses_as_a_table_with_every_row():
    from docutils.core import publish_doctree
    from docutils.nodes import row

    text = _doc_tables().rst_table(["loop", "N", "s/scenario"],
                                   [["paper fuzzy", 1, "0.0266"], ["skyhook", 10000, "0.000607"]])
    lines = text.splitlines()
    assert lines[1].startswith("loop ") and lines[3].endswith("0.0266")   # numbers right-aligned
    tree = publish_doctree(text, settings_overrides={"report_level": 2, "halt_level": 2})
    assert len(list(tree.findall(row))) == 3


def test_write_names_the_command_and_the_machine(tmp_path, monkeypatch):
    doc_tables = _doc_tables()
    monkeypatch.setattr(doc_tables, "GENERATED", tmp_path)
    path = doc_tables.write("x.rst", "table", "python benchmarks/x.py --write")
    head, _, body = path.read_text().partition("\n\n")
    assert head.startswith("Printed by ``python benchmarks/x.py --write`` on a machine with ")
    assert body == "table\n"

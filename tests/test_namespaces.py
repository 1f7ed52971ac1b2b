"""Namespaces: the root exports the modelling API; fuzzy, damper and paper stay namespaced.

Names that left the root (or ``mrcontrol.fuzzy``) still resolve, with a
``DeprecationWarning`` that names their new place; the deprecated modules
``mrcontrol.designs`` and ``mrcontrol.fuzzy.paper`` warn when imported. The
package has no import cycle.
"""

import ast
import importlib
import sys
from pathlib import Path

import pytest

import mrcontrol
from mrcontrol import damper, fuzzy, paper

PACKAGE = Path(mrcontrol.__file__).parent
SUBPACKAGES = {"fuzzy": fuzzy, "damper": damper, "paper": paper}


@pytest.mark.parametrize("name", sorted(mrcontrol._MOVED))
def test_an_old_root_name_warns_and_is_the_same_object(name):
    target = mrcontrol._MOVED[name]
    with pytest.warns(DeprecationWarning, match=rf"mrcontrol\.{name} .*use {target}\.{name}$") \
            as record:
        obj = getattr(mrcontrol, name)
    assert obj is getattr(importlib.import_module(target), name)
    assert record[0].filename == __file__          # points at the caller


def test_from_import_of_an_old_name_warns():
    with pytest.warns(DeprecationWarning, match="mrcontrol.fuzzy.MamdaniSystem"):
        from mrcontrol import MamdaniSystem
    assert MamdaniSystem is fuzzy.MamdaniSystem


@pytest.mark.parametrize("name", ["paper_fuzzy_system", "fuzzy_controller", "PAPER_RULE_TABLE",
                                  "PAPER_INPUT_LABELS", "PAPER_OUTPUT_LABELS"])
def test_the_paper_names_of_mrcontrol_fuzzy_warn(name):
    with pytest.warns(DeprecationWarning, match=f"use mrcontrol.paper.{name}"):
        obj = getattr(fuzzy, name)
    assert obj is getattr(paper, name)


@pytest.mark.parametrize("module, names", [
    ("mrcontrol.designs", ["TUNED_DESIGNS", "TUNING_SETUPS", "TUNING_STEP", "tuned_controller",
                           "tuned_closed_loop", "tune_for_paper"]),
    ("mrcontrol.fuzzy.paper", ["paper_fuzzy_system", "fuzzy_controller", "PAPER_RULE_TABLE",
                               "PAPER_INPUT_LABELS", "PAPER_OUTPUT_LABELS"]),
])
def test_a_deprecated_module_warns_on_import_and_reexports(module, names, monkeypatch):
    monkeypatch.delitem(sys.modules, module, raising=False)
    with pytest.warns(DeprecationWarning, match=rf"{module} is deprecated; use mrcontrol\.paper"):
        alias = importlib.import_module(module)
    assert sorted(alias.__all__) == sorted(names)
    for name in names:
        assert getattr(alias, name) is getattr(paper, name)


def test_unknown_names_raise_attribute_error():
    for namespace in (mrcontrol, fuzzy):
        with pytest.raises(AttributeError, match="no attribute 'nope'"):
            namespace.nope                                      # noqa: B018


def test_the_root_exports_no_toolkit_internal_or_private_name():
    exported = set(mrcontrol.__all__)
    assert len(exported) == len(mrcontrol.__all__)
    assert not exported & set(fuzzy.__all__)                   # the fuzzy toolkit
    assert not exported & set(mrcontrol._MOVED)
    assert not [n for n in exported if n.startswith(("_", "check_"))]
    # The damper's models and blocks are modelling API, its coefficient sets,
    # branch mechanism and hysteresis figures are not.
    assert exported & set(damper.__all__) == {
        "DamperModel", "ChoiPolynomialDamper", "SpencerBoucWen", "mr_damper",
        "current_driver", "damper_inverse", "bouc_wen_damper"}
    assert exported & set(paper.__all__) == {
        "PAPER_DURATION", "PAPER_DT", "paper_step", "paper_bump", "paper_damper",
        "paper_closed_loop", "fuzzy_controller"}


def test_reexported_names_are_the_namespaces_objects():
    for module in SUBPACKAGES.values():
        for name in set(module.__all__) & set(mrcontrol.__all__):
            assert getattr(mrcontrol, name) is getattr(module, name), name
    assert mrcontrol.CONTROLLERS["fuzzy"]().mrcontrol.key == \
        paper.fuzzy_controller().mrcontrol.key


def _imports(path, package):
    """Modules imported at module level by one file (relative imports resolved)."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - max(node.level - 1, 0)]
            module = ".".join(base + [node.module]) if node.level and node.module else \
                ".".join(base) if node.level else node.module
            yield module
            yield from (f"{module}.{alias.name}" for alias in node.names)


def test_no_import_cycles():
    """Module-level imports, an import of ``a.b.c`` also running ``a`` and ``a.b``."""
    import networkx as nx

    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ["mrcontrol", *path.relative_to(PACKAGE).with_suffix("").parts]
        is_package = parts[-1] == "__init__"
        name = ".".join(parts[:-1] if is_package else parts)
        modules[name] = (path, name if is_package else name.rpartition(".")[0])
    graph = nx.DiGraph()
    for name, (path, package) in modules.items():
        own = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)}
        for target in _imports(path, package):
            parts = target.split(".")
            for k in range(1, len(parts) + 1):
                dep = ".".join(parts[:k])
                if dep in modules and dep != name and dep not in own:
                    graph.add_edge(name, dep)
    assert list(nx.simple_cycles(graph)) == []

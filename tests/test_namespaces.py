"""The house: layered subpackages, a small root, no import cycle, no private name shared.

Every ``import`` statement of the package counts, those inside functions too.
"""

import ast
from pathlib import Path

import networkx as nx
import pytest

import mrcontrol

PACKAGE = Path(mrcontrol.__file__).parent

#: The layers, bottom to top: a module imports from its own layer or below.
LAYERS = [
    {"config", "blocks"},                           # vocabulary and rules
    {"model", "roads", "fuzzy"},                    # blocks
    {"damper", "controllers"},
    {"loop"},                                       # wiring
    {"engine"},
    {"metrics"},                                    # measures
    {"analysis"},
    {"studies"},                                    # studies, comparison, tuning
    {"paper"},
    {"cli"},
]
LAYER = {name: k for k, names in enumerate(LAYERS) for name in names}


def _modules():
    """``{dotted name: (path, package of its relative imports)}`` of every module."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = ["mrcontrol", *path.relative_to(PACKAGE).with_suffix("").parts]
        is_package = parts[-1] == "__init__"
        name = ".".join(parts[:-1] if is_package else parts)
        modules[name] = (path, name if is_package else name.rpartition(".")[0])
    return modules


MODULES = _modules()


def _imports(path, package):
    """``(module, imported names)`` of every import statement in a file, functions included."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            yield module, tuple(alias.name for alias in node.names)


def _targets(module, names):
    """The package modules an import statement runs: the module, its parents, submodules."""
    found = set()
    parts = module.split(".")
    for k in range(1, len(parts) + 1):
        if ".".join(parts[:k]) in MODULES:
            found.add(".".join(parts[:k]))
    found.update(f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES)
    return found


def _subpackage(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _edges():
    for name, (path, package) in MODULES.items():
        own = {".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)}
        for module, names in _imports(path, package):
            if module.split(".")[0] != "mrcontrol":
                continue
            for target in _targets(module, names) - own - {name}:
                yield name, target, names


def test_no_import_cycle_counting_imports_inside_functions():
    graph = nx.DiGraph((a, b) for a, b, _ in _edges())
    assert list(nx.simple_cycles(graph)) == []


def test_a_module_imports_only_from_its_layer_or_below():
    upward = sorted({(a, b) for a, b, _ in _edges()
                     if _subpackage(b) is not None and _subpackage(a) is not None
                     and LAYER[_subpackage(b)] > LAYER[_subpackage(a)]})
    assert upward == []


def test_every_subpackage_and_top_level_module_has_a_layer():
    top = {_subpackage(m) for m in MODULES if _subpackage(m)}
    assert top == set(LAYER)


def test_no_private_name_is_imported_from_another_subpackage():
    shared = []
    for a, b, names in _edges():
        if _subpackage(a) == _subpackage(b):
            continue
        private = [n for n in names if n.startswith("_")]
        private += [part for part in b.split(".")[1:] if part.startswith("_")
                    and part != "__init__"]
        if private:
            shared.append((a, b, private))
    assert shared == []


def test_the_root_is_small():
    top_level = [p for p in PACKAGE.glob("*.py")]
    assert len(top_level) <= 8, sorted(p.name for p in top_level)
    assert len(mrcontrol.__all__) <= 60
    assert len(set(mrcontrol.__all__)) == len(mrcontrol.__all__)
    assert not [n for n in mrcontrol.__all__ if n.startswith(("_", "check_"))]


def test_no_module_is_over_about_500_lines():
    long = {name: n for name, (path, _) in MODULES.items()
            if (n := len(path.read_text().splitlines())) > 520}
    assert long == {}


@pytest.mark.parametrize("name", sorted(mrcontrol.__all__))
def test_the_root_only_reexports(name):
    obj = getattr(mrcontrol, name)
    home = getattr(obj, "__module__", None)
    if home is None:                                # a constant: find its subpackage
        homes = [m for m in MODULES if m.count(".") == 1 and
                 name in getattr(__import__(m, fromlist=["_"]), "__all__", ())]
        assert homes, name
    else:
        assert home.startswith("mrcontrol.") and home != "mrcontrol", (name, home)


def test_every_subpackage_declares_what_it_exports():
    for module in MODULES:
        if module.count(".") == 1 and (PACKAGE / module.split(".")[1]).is_dir():
            package = __import__(module, fromlist=["_"])
            assert package.__all__, module
            for name in package.__all__:
                assert hasattr(package, name), (module, name)

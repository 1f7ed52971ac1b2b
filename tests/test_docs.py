"""Every public name is documented and listed in the API reference.

``docs/api.rst`` has one section for the root and one for each subpackage,
each opened by ``.. automodule:: mrcontrol`` or ``.. automodule::
mrcontrol.<subpackage>`` and listing names in ``autosummary`` tables. The
root's section lists every name of ``mrcontrol.__all__``. A subpackage's
section lists every name of its ``__all__``, under the subpackage's name or
where the same object is documented under another name (the root's, or that
of the subpackage that defines it). The public modules inside a
subpackage (:data:`PUBLIC_MODULES`, e.g. ``mrcontrol.blocks.checks``) have a
section of their own under the same rules. Every entry names a public object.
"""

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import mrcontrol

API = (Path(__file__).parent.parent / "docs" / "api.rst").read_text()

#: Every top-level module of the package but the command line (``mrcontrol --help``).
#: The public modules inside a subpackage, each with a section of its own.
PUBLIC_MODULES = ("blocks.checks",)
NAMESPACES = sorted([*(info.name for info in pkgutil.iter_modules(mrcontrol.__path__)
                       if info.name != "cli"), *PUBLIC_MODULES])


def _sections(text):
    """``{module: [dotted names]}``: the autosummary entries after each ``automodule``.

    An entry is relative to the current module (``.. currentmodule::``).
    """
    sections, section, current, in_table = {}, None, None, False
    for line in text.splitlines():
        if match := re.match(r"\.\. automodule:: (mrcontrol(?:\.\w+)*)$", line):
            section = current = match.group(1)
            in_table = False
            assert section not in sections, f"two sections for {section}"
            sections[section] = []
        elif match := re.match(r"\.\. currentmodule:: ([\w.]+)$", line):
            current = match.group(1)
        elif line.startswith(".. autosummary::"):
            in_table = True
        elif in_table and (match := re.match(r"   ~?([\w.]+)$", line)):
            assert section is not None, f"{line.strip()} is listed before any section"
            sections[section].append(f"{current}.{match.group(1)}")
        elif line and not line.startswith(" "):
            in_table = False
    return sections


SECTIONS = _sections(API)


def _resolve(dotted):
    """The object a dotted name refers to, and the module it is taken from."""
    parts = dotted.split(".")
    for k in range(len(parts) - 1, 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        obj = module
        for part in parts[k:]:
            obj = getattr(obj, part)
        return obj, module
    raise ImportError(dotted)


NAMESPACED = [(namespace, name) for namespace in NAMESPACES
              for name in importlib.import_module(f"mrcontrol.{namespace}").__all__]
ENTRIES = [(module, entry) for module, entries in SECTIONS.items() for entry in entries]


def test_the_root_and_every_subpackage_have_a_section():
    assert set(SECTIONS) == {"mrcontrol", *(f"mrcontrol.{n}" for n in NAMESPACES)}


@pytest.mark.parametrize("name", mrcontrol.__all__)
def test_root_name_is_listed_in_the_root_section(name):
    assert f"mrcontrol.{name}" in SECTIONS["mrcontrol"]


@pytest.mark.parametrize(("namespace", "name"), NAMESPACED)
def test_subpackage_name_is_listed_in_its_section(namespace, name):
    module = f"mrcontrol.{namespace}"
    obj = getattr(importlib.import_module(module), name)
    listed = [entry for entry in SECTIONS.get(module, []) if entry.rpartition(".")[2] == name]
    assert listed, f"{name} of {module}.__all__ is not listed in its section of docs/api.rst"
    assert any(_resolve(entry)[0] is obj for entry in listed), \
        f"{listed} in the section of {module} is not {module}.{name}"


@pytest.mark.parametrize(("module", "entry"), ENTRIES)
def test_every_entry_is_a_public_name(module, entry):
    _, home = _resolve(entry)
    name = entry.rpartition(".")[2]
    assert name in getattr(home, "__all__", ()), f"{entry}: not in {home.__name__}.__all__"


def _objects():
    """Every public function and class, once, under one of its documented names."""
    seen, found = set(), []
    for dotted in [f"mrcontrol.{n}" for n in mrcontrol.__all__] + \
            [f"mrcontrol.{ns}.{n}" for ns, n in NAMESPACED]:
        obj = _resolve(dotted)[0]
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and id(obj) not in seen:
            seen.add(id(obj))
            found.append(dotted)
    return found


@pytest.mark.parametrize("dotted", _objects())
def test_public_callable_has_a_numpydoc_docstring(dotted):
    obj = _resolve(dotted)[0]
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{dotted} has no docstring"
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters\n----------" in doc, f"{dotted} documents no parameters"

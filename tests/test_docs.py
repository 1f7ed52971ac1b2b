"""Every public name is documented and listed in the API reference.

Public names are those of ``mrcontrol.__all__`` (listed as ``mrcontrol.NAME``)
and those of the namespaced subpackages' ``__all__`` that the root does not
re-export (listed after ``.. automodule:: mrcontrol.fuzzy`` and so on, or as
``mrcontrol.fuzzy.NAME``).
"""

import importlib
import inspect
import re
from pathlib import Path

import pytest

import mrcontrol

API = (Path(__file__).parent.parent / "docs" / "api.rst").read_text()
NAMESPACES = ("fuzzy", "damper", "paper")
LISTED = set(re.findall(r"mrcontrol\.(\w+)", API))


def _namespaced_listing(text):
    """``namespace.NAME`` of the entries after ``.. automodule:: mrcontrol.namespace``."""
    listed, namespace = set(), None
    for line in text.splitlines():
        if match := re.match(r"\.\. automodule:: mrcontrol\.(\w+)$", line):
            namespace = match.group(1)
        elif namespace and (match := re.match(r"   (\w+)$", line)):
            listed.add(f"{namespace}.{match.group(1)}")
    return listed | set(re.findall(rf"mrcontrol\.((?:{'|'.join(NAMESPACES)})\.\w+)", text))


LISTED_NAMESPACED = _namespaced_listing(API)
NAMESPACED = [f"{namespace}.{name}" for namespace in NAMESPACES
              for name in importlib.import_module(f"mrcontrol.{namespace}").__all__
              if name not in mrcontrol.__all__]


def _object(dotted):
    namespace, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(f"mrcontrol.{namespace}".rstrip(".")), name)


@pytest.mark.parametrize("name", mrcontrol.__all__)
def test_public_name_is_in_the_api_reference(name):
    assert name in LISTED


@pytest.mark.parametrize("name", NAMESPACED)
def test_namespaced_name_is_in_the_api_reference(name):
    assert name in LISTED_NAMESPACED


@pytest.mark.parametrize("name", [n for n in [*mrcontrol.__all__, *NAMESPACED]
                                  if inspect.isfunction(_object(n))
                                  or inspect.isclass(_object(n))])
def test_public_callable_has_a_numpydoc_docstring(name):
    obj = _object(name)
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{name} has no docstring"
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters\n----------" in doc, f"{name} documents no parameters"

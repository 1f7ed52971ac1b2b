"""Every public name is documented and listed in the API reference."""

import inspect
import re
from pathlib import Path

import pytest

import mrcontrol

API = (Path(__file__).parent.parent / "docs" / "api.rst").read_text()
LISTED = set(re.findall(r"mrcontrol\.(\w+)", API))


@pytest.mark.parametrize("name", mrcontrol.__all__)
def test_public_name_is_in_the_api_reference(name):
    assert name in LISTED


@pytest.mark.parametrize("name", [n for n in mrcontrol.__all__
                                  if inspect.isfunction(getattr(mrcontrol, n))
                                  or inspect.isclass(getattr(mrcontrol, n))])
def test_public_callable_has_a_numpydoc_docstring(name):
    doc = inspect.getdoc(getattr(mrcontrol, name)) or ""
    assert doc.strip(), f"{name} has no docstring"
    obj = getattr(mrcontrol, name)
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters\n----------" in doc, f"{name} documents no parameters"

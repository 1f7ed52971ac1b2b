"""Sphinx extension: one page per public object, reachable by any of its names.

The API reference documents each object once, under one name (a root name
such as ``mrcontrol.simulate`` where the root re-exports it, else its
subpackage's). Two hooks make the other names work:

* a constant re-exported by a package keeps the ``#:`` comment of the module
  that defines it (autodoc reads comments only from the module it documents
  under, and would show nothing, or the docstring of the constant's type);
* a reference to another public name of a documented object
  (``:func:`mrcontrol.engine.simulate```, or ``:func:`simulate``` in the
  docstring of :mod:`mrcontrol.engine`), or to a module inside a documented
  subpackage (``:mod:`mrcontrol.engine.graph```), links to the page of that
  object or subpackage; a short name documented once in the package (a
  docstring's ``:class:`BlockInfo``` quoted in a summary table) links to it.
"""

import functools
import importlib
import pkgutil
import types

from sphinx.pycode import ModuleAnalyzer
from sphinx.util.nodes import make_refnode

_MISSING = object()


@functools.cache
def _modules():
    package = importlib.import_module("mrcontrol")
    names = ["mrcontrol"] + [info.name for info in
                             pkgutil.walk_packages(package.__path__, "mrcontrol.")]
    return tuple(importlib.import_module(name) for name in names)


def _resolve(dotted):
    """The object a dotted name refers to, or ``_MISSING``."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for part in parts[k:]:
            obj = getattr(obj, part, _MISSING)
            if obj is _MISSING:
                break
        return obj
    return _MISSING


def _comment(fullname):
    parent, _, name = fullname.rpartition(".")
    obj = _resolve(fullname)
    if obj is _MISSING:
        return None
    for module in _modules():
        if module.__dict__.get(name, _MISSING) is obj:
            docs = ModuleAnalyzer.for_module(module.__name__).find_attr_docs()
            if ("", name) in docs:
                return list(docs["", name])
    return None


def _process_docstring(app, what, name, obj, options, lines):
    if what == "data" and name.startswith("mrcontrol."):
        comment = _comment(name)
        if comment is not None:
            lines[:] = comment


_DOCUMENTED = {}


def _documented(domain):
    """``{(id(object), last name): documented name}`` of the documented objects."""
    key = (id(domain), len(domain.objects))
    if key in _DOCUMENTED:
        return _DOCUMENTED[key]
    found = _DOCUMENTED[key] = {}
    for name, entry in list(domain.objects.items()):
        if name.startswith("mrcontrol.") and entry.objtype != "module":
            obj = _resolve(name)
            if obj is not _MISSING:
                found.setdefault((id(obj), name.rpartition(".")[2]), name)
    return found


def _target(node):
    """The dotted name a reference means, and its object (relative names included)."""
    target, module, cls = node.get("reftarget", ""), node.get("py:module"), node.get("py:class")
    candidates = [target] if target.startswith("mrcontrol.") else []
    if module and module.startswith("mrcontrol"):
        candidates += [f"{module}.{cls}.{target}"] if cls else []
        candidates.append(f"{module}.{target}")
    for candidate in candidates:
        obj = _resolve(candidate)
        if obj is not _MISSING:
            return candidate, obj
    return None, _MISSING


def _unique(app, domain, node, contnode):
    """A short name documented once in the package (a docstring's summary in a table)."""
    short = node.get("reftarget", "")
    if not short or short.startswith("mrcontrol.") or node.get("py:module") is None:
        return None
    found = {(entry.docname, entry.node_id): name for name, entry in domain.objects.items()
             if name.startswith("mrcontrol.") and name.endswith("." + short)}
    if len(found) != 1:                 # (a class's canonical name is the same entry)
        return None
    (docname, node_id), name = found.popitem()
    return make_refnode(app.builder, node["refdoc"], docname, node_id, contnode, name)


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    target, obj = _target(node)
    if obj is _MISSING:
        return _unique(app, domain, node, contnode)
    if isinstance(obj, types.ModuleType):
        parts = target.split(".")
        names = [".".join(parts[:k]) for k in range(len(parts) - 1, 0, -1)]
        name = next((n for n in names if n in domain.objects), None)
    else:
        name = _documented(domain).get((id(obj), target.rpartition(".")[2]))
    if name is None:
        return None
    entry = domain.objects[name]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode,
                        name)


def setup(app):
    app.connect("autodoc-process-docstring", _process_docstring)
    app.connect("missing-reference", _missing_reference)
    return {"parallel_read_safe": True, "version": "1"}

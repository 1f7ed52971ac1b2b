"""Deprecated names and modules: one warning, pointing at the code that used them."""

from __future__ import annotations

import importlib
import warnings

__all__ = ["warn_moved", "moved_attribute"]


def warn_moved(old, new, stacklevel=2):
    """Warn that ``old`` (a dotted name) is deprecated in favour of ``new``.

    ``stacklevel`` counts as for :func:`warnings.warn` from the caller of this
    function (the import machinery is skipped, so a deprecated module's
    warning points at the code that imported it). Messages start with
    ``"mrcontrol."``: ``-W "error:mrcontrol.:DeprecationWarning"`` turns
    exactly these into errors.
    """
    warnings.warn(f"{old} is deprecated; use {new}", DeprecationWarning,
                  stacklevel=stacklevel + 1)


def moved_attribute(module, moved, name):
    """The object of a name that left ``module``, with a :class:`DeprecationWarning`.

    Parameters
    ----------
    module : str
        Name of the module the name was taken from (``"mrcontrol"``).
    moved : dict
        Old name -> the module that holds it now (``"mrcontrol.fuzzy"``).
    name : str
        The name looked up.

    Raises
    ------
    AttributeError
        If ``name`` did not move.
    """
    if name not in moved:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    target = moved[name]
    warn_moved(f"{module}.{name}", f"{target}.{name}", stacklevel=3)
    return getattr(importlib.import_module(target), name)

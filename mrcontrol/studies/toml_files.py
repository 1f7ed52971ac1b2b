"""TOML for study files: :mod:`tomllib` to read, a small writer for plain data (private).

The writer covers what a :class:`~mrcontrol.StudySpec` holds: strings,
booleans, integers, finite floats, lists of them, and tables (nested tables
become ``[a.b]`` sections, lists of tables ``[[a]]`` sections, tables inside
lists inline tables). Floats are written with :func:`repr`, so they read
back exactly.
"""

from __future__ import annotations

import json
import math
import re

__all__ = ["read_toml", "write_toml"]

_BARE = re.compile(r"[A-Za-z0-9_-]+\Z")


def read_toml(text):
    """Parse TOML text; a syntax error is a ``ValueError`` that says where."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise ValueError("reading TOML needs Python 3.11 or the 'tomli' package") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"the study file is not valid TOML: {error}") from None


def _key(key):
    return key if _BARE.match(key) else json.dumps(key, ensure_ascii=False)


def _value(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a study value must be finite, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"TOML cannot hold a {type(value).__name__}: {value!r}")


def _is_tables(value):
    return isinstance(value, list) and value and all(isinstance(v, dict) for v in value)


def _section(lines, path, table):
    plain = [(k, v) for k, v in table.items() if not isinstance(v, dict) and not _is_tables(v)]
    if path and (plain or not table):
        lines.append(f"\n[{'.'.join(map(_key, path))}]")
    lines.extend(f"{_key(k)} = {_value(v)}" for k, v in plain)
    for key, value in table.items():
        if isinstance(value, dict):
            _section(lines, [*path, key], value)
        elif _is_tables(value):
            for item in value:
                lines.append(f"\n[[{'.'.join(map(_key, [*path, key]))}]]")
                lines.extend(f"{_key(k)} = {_value(v)}" for k, v in item.items())


def write_toml(data):
    """TOML text of a dict of plain data (see the module docstring)."""
    lines = []
    _section(lines, [], data)
    return "\n".join(lines).lstrip("\n") + "\n"

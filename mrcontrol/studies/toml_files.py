"""Study files: TOML read with :mod:`tomllib`, a small writer for plain data, and profiles.

Every reader here checks what it reads and refuses a malformed file with a
``ValueError`` that names the file and what is wrong with it.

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
from pathlib import Path

import numpy as np

__all__ = ["read_toml", "write_toml", "read_text", "read_profile"]

_BARE = re.compile(r"[A-Za-z0-9_-]+\Z")


def read_text(path, what="file"):
    """The text of a UTF-8 file (a leading byte-order mark dropped).

    Raises
    ------
    ValueError
        If the file is not UTF-8 text (binary data, another encoding).
    OSError
        If it cannot be read.
    """
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ValueError(f"{what} {str(path)!r} is not UTF-8 text (byte {error.start}: "
                         f"{error.reason}); save it as UTF-8") from None
    if "\x00" in text:
        raise ValueError(f"{what} {str(path)!r} holds NUL bytes: it is binary data, not text")
    return text


def read_profile(path):
    """A measured road profile from a CSV file: ``distance, height`` (m) per line.

    Blank lines and lines that start with ``#`` are skipped; every other line
    holds two numbers separated by a comma.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    distance, height : numpy.ndarray
        Finite; ``distance`` strictly increasing, at least two samples.

    Raises
    ------
    ValueError
        If the file is not UTF-8 text, a line does not hold two numbers, a
        value is not finite, there are fewer than two samples or the
        distance does not increase (the message names the file and line).
    OSError
        If it cannot be read.
    """
    where = f"measured road profile {str(path)!r}"
    rows, lines = [], []
    for number, line in enumerate(read_text(path, "measured road profile").splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = line.split(",")
        if len(cells) != 2:
            raise ValueError(f"{where}, line {number}: expected 2 comma-separated columns "
                             f"(distance, height in m), got {len(cells)}: {line[:60]!r}")
        try:
            values = [float(c) for c in cells]
        except ValueError:
            raise ValueError(f"{where}, line {number}: the cells must be numbers (distance, "
                             f"height in m; no header, comments start with #), got "
                             f"{line[:60]!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"{where}, line {number}: values must be finite, got "
                             f"{line[:60]!r}")
        rows.append(values)
        lines.append(number)
    if len(rows) < 2:
        raise ValueError(f"{where} holds {len(rows)} sample(s); a profile needs at least two "
                         "lines 'distance, height'")
    profile = np.array(rows)
    steps = np.diff(profile[:, 0])
    if not (steps > 0).all():
        k = int(np.argmax(~(steps > 0))) + 1
        raise ValueError(f"{where}, line {lines[k]}: the distance must increase strictly, "
                         f"got {float(profile[k, 0])!r} after {float(profile[k - 1, 0])!r}")
    return profile[:, 0], profile[:, 1]


def read_toml(text, where="the study file"):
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
        raise ValueError(f"{where} is not valid TOML: {error}") from None
    except RecursionError:
        raise ValueError(f"{where} nests arrays or tables too deeply to be a study") from None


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

"""Argument validation with one set of rules for the whole package (private).

Rules: a number is a real number (``bool`` and ``str`` are not); it must be
finite; ranges are stated in the message with the argument's name, e.g.
``"c_sky must be >= 0, got -1.0"``.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

__all__ = ["real", "positive", "integer", "choice", "real_array", "range_text", "block_name",
           "at_most", "sequence", "mapping", "file_path"]


def range_text(low=None, high=None, low_open=False, high_open=False):
    """Words for an accepted range, e.g. ``"> 0"`` or ``"in [0, 2]"``."""
    if low is not None and high is not None:
        left, right = ("(" if low_open else "["), (")" if high_open else "]")
        return f"in {left}{low:g}, {high:g}{right}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}"
    return "finite"


def real(value, name, *, low=None, high=None, low_open=False, high_open=False):
    """``value`` as a float after type and range checks; errors name ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        out = float(value)
    except OverflowError:                       # an int beyond the float range
        raise ValueError(f"{name} must be finite, got an integer of "
                         f"{len(str(abs(int(value))))} digits") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if (low is not None and (out < low or (low_open and out == low))) or \
            (high is not None and (out > high or (high_open and out == high))):
        raise ValueError(
            f"{name} must be {range_text(low, high, low_open, high_open)}, got {value!r}")
    return out


def positive(value, name):
    """A finite number > 0."""
    return real(value, name, low=0.0, low_open=True)


def at_most(value, limit, name):
    """``value`` (already checked) if it is <= ``limit``, a guard against huge values.

    Kept apart from the lower-bound checks so that their messages (``"> 0"``)
    stay the same for every argument that also has a guard.
    """
    if value > limit:
        raise ValueError(f"{name} must be <= {limit:g}, got {value!r}")
    return value


def integer(value, name, *, low=None, high=None):
    """An ``int`` (not ``bool``) within ``[low, high]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{name} must be an integer {range_text(low, high)}, got {value!r}")
    return value


def block_name(value, name="name"):
    """A name of a block, signal or metric: an identifier (letters, digits, ``_``).

    The one name rule of the toolbox. python-control addresses signals as
    ``system.signal`` and block parameters as ``<block>_<name>``; study
    tables name columns ``<metric>:<signal>``: a dot, colon or space in a
    name would make it ambiguous.
    """
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, got {value!r}")
    if not value.isidentifier():
        raise ValueError(f"{name} must be an identifier (letters, digits and '_', not "
                         f"starting with a digit), got {value!r}")
    return value


def sequence(value, name):
    """``value`` as a list: any iterable but a string, bytes, a mapping or a 0-d array."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable) or \
            (isinstance(value, np.ndarray) and value.ndim == 0):
        raise TypeError(f"{name} must be a sequence (list or tuple), got {value!r}")
    return list(value)


def mapping(value, name):
    """``value`` as a ``dict`` if it is a mapping (a ``dict``)."""
    if not isinstance(value, Mapping):
        raise TypeError(f"{name} must be a dict, got {value!r}")
    return dict(value)


def choice(value, name, accepted):
    """``value`` if it is one of ``accepted``; the message lists them."""
    if not isinstance(value, str) or value not in accepted:
        raise ValueError(
            f"{name} must be one of {', '.join(map(repr, accepted))}, got {value!r}")
    return value


def real_array(value, name, *, low=None, high=None, low_open=False, high_open=False):
    """A float array of finite values within a range (every element checked)."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number or an array of them") from None
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.number)
                                 and not np.issubdtype(arr.dtype, np.complexfloating)):
        raise TypeError(f"{name} must be a real number or an array of them, got {value!r}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    bad = np.zeros(arr.shape, dtype=bool)
    if low is not None:
        bad |= (arr < low) | ((arr == low) if low_open else False)
    if high is not None:
        bad |= (arr > high) | ((arr == high) if high_open else False)
    if bad.any():
        first = arr[bad].ravel()[0]
        raise ValueError(
            f"{name} must be {range_text(low, high, low_open, high_open)}, got {first!r}")
    return arr


def file_path(value, name):
    """``value`` as a :class:`pathlib.Path`: a non-empty ``str`` or ``os.PathLike`` of one.

    Whether the path exists is left to the caller (an ``OSError`` there).
    """
    text = os.fspath(value) if isinstance(value, (str, os.PathLike)) else None
    if not isinstance(text, str):
        raise TypeError(f"{name} must be a path (a str or os.PathLike), got "
                        f"{type(value).__name__}")
    if not text or "\0" in text:
        raise ValueError(f"{name} must be a non-empty path without NUL characters, "
                         f"got {text!r}")
    return Path(text)

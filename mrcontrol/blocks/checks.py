"""Argument checks with one set of rules for the whole package.

Every public function of mrcontrol validates its arguments with these
functions, and a block factory written outside the package may use them to
answer bad arguments the same way (see :doc:`/blocks`). Each check takes
the value and the argument's ``name``, returns the value in its checked
form (a ``float``, an ``int``, a ``list``, ...) and raises otherwise.

The rules:

- A number is a real number: ``bool``, ``str``, complex numbers and
  ``None`` are not. It must be finite: NaN and infinities are refused,
  as is an integer beyond the float range.
- A wrong type raises :class:`TypeError`, a wrong value
  :class:`ValueError`; the message starts with the argument's ``name``
  and states the accepted range, e.g. ``"c_sky must be >= 0, got -1.0"``.
- The checks' own arguments (bounds, flags, accepted names) are checked
  as well, so a mistake in a call names ``low``, ``high_open``,
  ``accepted``... instead of passing silently.

Examples
--------
>>> from mrcontrol.blocks.checks import real
>>> real(3000, "c_sky", low=0.0)
3000.0
>>> real(-1.0, "c_sky", low=0.0)
Traceback (most recent call last):
...
ValueError: c_sky must be >= 0, got -1.0
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Collection, Iterable, Mapping
from pathlib import Path

import numpy as np

__all__ = ["real", "positive", "integer", "choice", "real_array", "range_text", "block_name",
           "at_most", "sequence", "mapping", "file_path", "flag"]


def _bound(value, name):
    """A range bound: ``None`` or a real number that is not NaN (infinities are allowed)."""
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number or None, got {value!r}")
    if value != value:
        raise ValueError(f"{name} must be a real number or None, got {value!r}")
    return value


def flag(value, name):
    """``value`` as a ``bool`` if it is ``True`` or ``False`` (numpy's too), else a TypeError.

    Parameters
    ----------
    value, name : object, str
        The flag and its name; ``0``, ``"no"``, ``None``, NaN and arrays are not flags.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {value!r}")


def _range(low, high, low_open, high_open):
    """The checked bounds and flags of a range."""
    return (_bound(low, "low"), _bound(high, "high"), flag(low_open, "low_open"),
            flag(high_open, "high_open"))


def range_text(low=None, high=None, low_open=False, high_open=False):
    """Words for an accepted range, as the checks' messages state it.

    Parameters
    ----------
    low, high : float, optional
        The bounds; ``None`` for none.
    low_open, high_open : bool, optional
        Whether a bound itself is excluded (``> low`` instead of ``>= low``).

    Returns
    -------
    str
        ``"in [low, high]"`` (brackets by openness), ``">= low"``,
        ``"<= high"``, ``"> low"``... or ``"finite"`` without bounds.

    Raises
    ------
    TypeError
        If a bound is neither a real number nor ``None``, or a flag is not a bool.
    ValueError
        If a bound is NaN.

    Examples
    --------
    >>> range_text(0.0, low_open=True)
    '> 0'
    >>> range_text(0.0, 2.0, high_open=True)
    'in [0, 2)'
    """
    low, high, low_open, high_open = _range(low, high, low_open, high_open)
    if low is not None and high is not None:
        left, right = ("(" if low_open else "["), (")" if high_open else "]")
        return f"in {left}{low:g}, {high:g}{right}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}"
    return "finite"


def real(value, name, *, low=None, high=None, low_open=False, high_open=False):
    """A finite real number within a range, as a ``float``.

    Parameters
    ----------
    value : object
        The argument to check.
    name : str
        The argument's name, for the messages.
    low, high : float, optional
        Bounds of the accepted range; ``None`` for none.
    low_open, high_open : bool, optional
        Whether a bound itself is excluded.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``value`` is not a real number (``bool`` and ``str`` are not), or
        a bound or flag is of a wrong type.
    ValueError
        If ``value`` is not finite or outside the range (the message states
        the range, :func:`range_text`), or a bound is NaN.

    Examples
    --------
    >>> real(2, "gain", low=0.0, high=10.0)
    2.0
    >>> real(0.0, "mass", low=0.0, low_open=True)
    Traceback (most recent call last):
    ...
    ValueError: mass must be > 0, got 0.0
    """
    if low is not None or high is not None or low_open is not False or high_open is not False:
        low, high, low_open, high_open = _range(low, high, low_open, high_open)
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
    """A finite real number > 0, as a ``float``.

    Parameters
    ----------
    value : object
        The argument to check.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        If ``value`` is not a real number.
    ValueError
        If ``value`` is not finite or not > 0.
    """
    return real(value, name, low=0.0, low_open=True)


def at_most(value, limit, name):
    """``value`` if it is <= ``limit``: a guard against huge values.

    Kept apart from the lower-bound checks so that their messages (``"> 0"``)
    stay the same for every argument that also has a guard: call it on the
    result of another check, ``at_most(positive(v, "speed"), 100.0, "speed")``.

    Parameters
    ----------
    value : int or float
        The argument, already checked by another check.
    limit : float
        The largest accepted value.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    int or float
        ``value``, unchanged.

    Raises
    ------
    TypeError
        If ``value`` or ``limit`` is not a real number.
    ValueError
        If ``value`` is not finite or over ``limit``, or ``limit`` is NaN.
    """
    if isinstance(limit, (bool, np.bool_)) or not isinstance(limit, numbers.Real) or \
            limit != limit:
        raise TypeError(f"limit must be a real number, got {limit!r}")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    if value != value:
        raise ValueError(f"{name} must be finite, got {value!r}")
    if value > limit:
        raise ValueError(f"{name} must be <= {limit:g}, got {value!r}")
    return value


def integer(value, name, *, low=None, high=None):
    """An ``int`` (not a ``bool``) within ``[low, high]``.

    Parameters
    ----------
    value : object
        The argument to check; any integral number (``numpy.int64``
        included).
    name : str
        The argument's name, for the messages.
    low, high : int, optional
        Bounds of the accepted range (both included); ``None`` for none.

    Returns
    -------
    int

    Raises
    ------
    TypeError
        If ``value`` is not an integer, or a bound is not a real number.
    ValueError
        If ``value`` is outside the range, or a bound is NaN.

    Examples
    --------
    >>> integer(3, "count", low=1)
    3
    >>> integer(0, "count", low=1)
    Traceback (most recent call last):
    ...
    ValueError: count must be an integer >= 1, got 0
    """
    if low is not None or high is not None:
        low, high = _bound(low, "low"), _bound(high, "high")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{name} must be an integer {range_text(low, high)}, got {value!r}")
    return value


def block_name(value, name="name"):
    """A name of a block, fault, signal or metric: an identifier (letters, digits, ``_``).

    The one name rule of the toolbox. python-control addresses signals as
    ``system.signal`` and block parameters as ``<block>_<name>``; study
    tables name columns ``<metric>:<signal>``: a dot, colon or space in a
    name would make it ambiguous.

    Parameters
    ----------
    value : object
        The name to check.
    name : str, optional
        The argument's name, for the messages (default ``"name"``).

    Returns
    -------
    str

    Raises
    ------
    TypeError
        If ``value`` is not a string.
    ValueError
        If ``value`` is not an identifier (:meth:`str.isidentifier`).

    Examples
    --------
    >>> block_name("controller")
    'controller'
    >>> block_name(3, "signal")
    Traceback (most recent call last):
    ...
    TypeError: signal must be a string, got 3
    """
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, got {value!r}")
    if not value.isidentifier():
        raise ValueError(f"{name} must be an identifier (letters, digits and '_', not "
                         f"starting with a digit), got {value!r}")
    return value


def sequence(value, name):
    """``value`` as a ``list``: any iterable but a string, bytes, a mapping or a 0-d array.

    Only the container is checked; its items are returned as they are, for
    the caller to check.

    Parameters
    ----------
    value : object
        The argument to check (a list, a tuple, an array, a generator...).
    name : str
        The argument's name, for the messages.

    Returns
    -------
    list

    Raises
    ------
    TypeError
        If ``value`` is not such an iterable.

    Examples
    --------
    >>> sequence(("a_s", "v_s"), "sensors")
    ['a_s', 'v_s']
    """
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable) or \
            (isinstance(value, np.ndarray) and value.ndim == 0):
        raise TypeError(f"{name} must be a sequence (list or tuple), got {value!r}")
    return list(value)


def mapping(value, name):
    """``value`` as a ``dict`` if it is a mapping.

    Only the container is checked; its keys and values are returned as they
    are, for the caller to check.

    Parameters
    ----------
    value : object
        The argument to check.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    dict
        A new dict (a copy of ``value``).

    Raises
    ------
    TypeError
        If ``value`` is not a :class:`collections.abc.Mapping`.
    """
    if not isinstance(value, Mapping):
        raise TypeError(f"{name} must be a dict, got {value!r}")
    return dict(value)


def choice(value, name, accepted):
    """``value`` if it is one of the strings ``accepted``; the message lists them.

    Parameters
    ----------
    value : object
        The argument to check.
    name : str
        The argument's name, for the messages.
    accepted : collection of str
        The accepted values (a tuple, a set, or a dict's keys), not empty.

    Returns
    -------
    str
        ``value``, unchanged.

    Raises
    ------
    ValueError
        If ``value`` is not one of ``accepted`` (anything but a string is
        not), or ``accepted`` is empty.
    TypeError
        If ``accepted`` is not a collection of strings.

    Examples
    --------
    >>> choice("rk4", "solver", ("rk4", "heun"))
    'rk4'
    >>> choice("euler", "solver", ("rk4", "heun"))
    Traceback (most recent call last):
    ...
    ValueError: solver must be one of 'rk4', 'heun', got 'euler'
    """
    if isinstance(accepted, (str, bytes)) or not isinstance(accepted, Collection) or \
            not all(isinstance(a, str) for a in accepted):
        raise TypeError(f"accepted must be a collection of strings, got {accepted!r}")
    if not accepted:
        raise ValueError("accepted must name at least one value, got an empty collection")
    if not isinstance(value, str) or value not in accepted:
        raise ValueError(
            f"{name} must be one of {', '.join(map(repr, accepted))}, got {value!r}")
    return value


def real_array(value, name, *, low=None, high=None, low_open=False, high_open=False):
    """A float array of finite values within a range (every element checked).

    Parameters
    ----------
    value : array_like
        The argument to check: a real number or an array of them, of any
        shape.
    name : str
        The argument's name, for the messages.
    low, high : float, optional
        Bounds of the accepted range; ``None`` for none.
    low_open, high_open : bool, optional
        Whether a bound itself is excluded.

    Returns
    -------
    numpy.ndarray
        Of dtype ``float`` and the shape of ``value``.

    Raises
    ------
    TypeError
        If ``value`` holds anything but real numbers (booleans, strings and
        complex numbers are refused), or a bound or flag is of a wrong type.
    ValueError
        If an element is not finite or outside the range (the message gives
        the first one), or a bound is NaN.

    Examples
    --------
    >>> real_array([0.5, 1.0], "current", low=0.0, high=2.0)
    array([0.5, 1. ])
    >>> real_array([0.5, float("nan")], "current")
    Traceback (most recent call last):
    ...
    ValueError: current must be finite, got [0.5, nan]
    """
    if low is not None or high is not None or low_open is not False or high_open is not False:
        low, high, low_open, high_open = _range(low, high, low_open, high_open)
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

    Parameters
    ----------
    value : str or os.PathLike
        The argument to check.
    name : str
        The argument's name, for the messages.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    TypeError
        If ``value`` is neither a ``str`` nor an ``os.PathLike`` of one
        (``bytes`` paths are refused).
    ValueError
        If ``value`` is empty or holds a NUL character.
    """
    text = os.fspath(value) if isinstance(value, (str, os.PathLike)) else None
    if not isinstance(text, str):
        raise TypeError(f"{name} must be a path (a str or os.PathLike), got "
                        f"{type(value).__name__}")
    if not text or "\0" in text:
        raise ValueError(f"{name} must be a non-empty path without NUL characters, "
                         f"got {text!r}")
    return Path(text)

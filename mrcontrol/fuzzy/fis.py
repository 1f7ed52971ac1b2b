"""Read and write MATLAB Fuzzy Logic Toolbox ``.fis`` files (Mamdani subset).

Supported: ``Type='mamdani'``; membership functions ``trimf``, ``trapmf``,
``gaussmf`` and ``gauss2mf``; ``AndMethod`` min/prod, ``OrMethod``
max/probor, ``ImpMethod`` min/prod, ``AggMethod`` max/sum, ``DefuzzMethod``
centroid/bisector/mom/som/lom; the optional ``NumSamplePoints`` (absent in
older files; default 101), kept as :attr:`MamdaniSystem.num_sample_points`.
A rule line ``i1 i2 ..., o1 ... (w) : c`` lists 1-based term indices of the
inputs (0 = don't care, negative = NOT) and outputs, the weight ``w`` in
[0, 1] and the connection ``c`` (1 = AND, 2 = OR).

The file layout (``[System]``, ``[Input1]``..., ``[Output1]``...,
``[Rules]``, ``key=value`` lines, ``MFk='label':'type',[params]``, ``%``
comments) is the one written by MATLAB's ``writefis`` for version 2.0 files.

Hostile input: :func:`parse_fis` only reads text (nothing is evaluated or
imported).  A non-string argument is a ``TypeError``; every problem in the
text, down to a NaN breakpoint or a rule naming a term that does not exist,
is a ``ValueError`` whose message starts with ``line N:``.  Unknown ``key=value``
lines are ignored; unknown sections are errors.
"""

import math
import os
import re

import numpy as np

from .inference import MamdaniSystem
from .membership import Gaussian, Gaussian2, Trapezoidal, Triangular
from .rules import Rule, RuleBase
from .variables import LinguisticVariable

__all__ = ["read_fis", "write_fis", "parse_fis", "format_fis"]

_MF_TYPES = {"trimf": (Triangular, 3), "trapmf": (Trapezoidal, 4), "gaussmf": (Gaussian, 2),
             "gauss2mf": (Gaussian2, 4)}
_METHODS = {"AndMethod": ("min", "prod"), "OrMethod": ("max", "probor"),
            "ImpMethod": ("min", "prod"), "AggMethod": ("max", "sum"),
            "DefuzzMethod": ("centroid", "bisector", "mom", "som", "lom")}
_SECTION = re.compile(r"^(System|Rules|Input|Output)(\d{0,6})$")
_MF_START = re.compile(r"^MF\w*\s*=")
_MF_LINE = re.compile(r"^MF(\d{1,6})\s*=\s*'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]$")
# unambiguous (linear-time) patterns: no nested or adjacent repeats of one class
_NUMBER = re.compile(r"^[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d{1,4})?$")
_INTEGER = re.compile(r"^[+-]?\d{1,9}$")
_RULE_LINE = re.compile(r"^([^():]*)\(([^()]*)\)\s*:\s*(\S*)$")
_DEFAULT_SAMPLES = 101


def _error(lineno, message):
    return ValueError(f"line {lineno}: {message}")


def _unquote(value):
    value = value.strip()
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1]
    return value


def _number(token, lineno, what):
    value = float(token) if len(token) <= 64 and _NUMBER.match(token) else math.nan
    if not math.isfinite(value):
        raise _error(lineno, f"{what} must be a finite number, got {token!r}")
    return value


def _integer(token, lineno, what, low=None, high=None):
    if not _INTEGER.match(token):
        raise _error(lineno, f"{what} must be an integer, got {token!r}")
    value = int(token)
    if (low is not None and value < low) or (high is not None and value > high):
        bounds = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise _error(lineno, f"{what} must be {bounds}, got {value}")
    return value


def _vector(value, lineno, what, count):
    """``[a b ...]`` (commas allowed) with exactly `count` finite numbers."""
    value = value.strip()
    if not (value.startswith("[") and value.endswith("]")):
        raise _error(lineno, f"{what} must be a bracketed list [...], got {value!r}")
    tokens = value[1:-1].replace(",", " ").split()
    if len(tokens) != count:
        raise _error(lineno, f"{what} needs {count} numbers, got {len(tokens)}")
    return [_number(t, lineno, what) for t in tokens]


def _key_values(lines, section, skip=None):
    """``{key: (lineno, value)}`` of ``key=value`` lines (`skip` lines handled elsewhere)."""
    keys = {}
    for lineno, line in lines:
        if skip is not None and skip.match(line):
            continue
        key, eq, value = line.partition("=")
        key = key.strip()
        if not eq or not key:
            raise _error(lineno, f"expected key=value in [{section}], got {line!r}")
        if key in keys:
            raise _error(lineno, f"{key} is given twice in [{section}] "
                                 f"(first on line {keys[key][0]})")
        keys[key] = (lineno, value.strip())
    return keys


def _sections(text):
    """``{(kind, index): (header_lineno, [(lineno, line), ...])}`` in file order."""
    sections, current = {}, None
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    for lineno, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line or line.startswith(("%", "#")):
            continue
        if line.startswith("["):
            m = _SECTION.match(line[1:-1].strip()) if line.endswith("]") else None
            if m is None or (m[1] in ("Input", "Output")) != bool(m[2]):
                raise _error(lineno, f"unknown section {raw.strip()!r}; expected [System], "
                                     "[Input<n>], [Output<n>] or [Rules]")
            key = (m[1], int(m[2] or 0))
            if key in sections:
                raise _error(lineno, f"section {line} appears twice "
                                     f"(first on line {sections[key][0]})")
            current = sections[key] = (lineno, [])
        elif current is None:
            raise _error(lineno, f"content before the first [Section]: {raw.strip()!r}")
        else:
            current[1].append((lineno, line))
    return sections


def _term(lineno, match):
    """``(index, label, MembershipFunction)`` of an ``MFk=...`` line."""
    idx, label, kind, params = match.groups()
    idx = _integer(idx, lineno, "the MF index", low=1)
    if not label or label != label.strip() or len(label.split()) != 1:
        raise _error(lineno, f"term labels must be one word without spaces, got {label!r}")
    if kind not in _MF_TYPES:
        raise _error(lineno, f"membership type {kind!r} not supported; "
                             f"accepted: {sorted(_MF_TYPES)}")
    cls, n = _MF_TYPES[kind]
    values = _vector(f"[{params}]", lineno, f"MF{idx} {label!r}: {kind} parameters", n)
    try:
        return idx, label, cls(*values)
    except (TypeError, ValueError) as exc:
        raise _error(lineno, f"MF{idx} {label!r}: {exc}") from None


def _variable(section, header, lines, names):
    mfs = {}
    for lineno, line in lines:
        if _MF_START.match(line):
            m = _MF_LINE.match(line)
            if m is None:
                raise _error(lineno, f"cannot read membership function {line!r}; "
                                     "expected MFk='label':'type',[params]")
            idx, label, mf = _term(lineno, m)
            if idx in mfs:
                raise _error(lineno, f"MF{idx} is defined twice in [{section}]")
            if label in [lab for lab, _ in mfs.values()]:
                raise _error(lineno, f"term label {label!r} repeats in [{section}]")
            mfs[idx] = (label, mf)
    keys = _key_values(lines, section, skip=_MF_START)
    for key in ("Name", "Range"):
        if key not in keys:
            raise _error(header, f"[{section}] needs {key}=")
    lineno, name = keys["Name"][0], _unquote(keys["Name"][1])
    if not name:
        raise _error(lineno, "the variable name is empty")
    if name in names:
        raise _error(lineno, f"variable name {name!r} is used twice")
    lo, hi = _vector(keys["Range"][1], keys["Range"][0], "Range", 2)
    if not (lo < hi and math.isfinite(hi - lo)):
        raise _error(keys["Range"][0], f"Range needs lo < hi (and a finite width), got "
                                       f"[{lo:g} {hi:g}]")
    n_line, n = keys.get("NumMFs", (header, str(len(mfs))))
    n = _integer(n, n_line, "NumMFs", low=1)
    if len(mfs) != n or sorted(mfs) != list(range(1, n + 1)):
        raise _error(n_line, f"[{section}] declares NumMFs={n} but defines "
                             f"{', '.join(f'MF{k}' for k in sorted(mfs)) or 'none'}")
    names.add(name)
    try:
        return LinguisticVariable(name, (lo, hi), {mfs[i][0]: mfs[i][1] for i in sorted(mfs)})
    except (TypeError, ValueError) as exc:
        raise _error(keys["Range"][0], str(exc)) from None


def _rule(lineno, line, inputs, outputs):
    m = _RULE_LINE.match(line)
    if m is None:
        raise _error(lineno, f"cannot read rule {line!r}; expected 'i1 i2, o1 (weight) : c'")
    body, weight, conn = m.groups()
    parts = body.split(",")
    if len(parts) > 2:
        raise _error(lineno, f"a rule has one comma (inputs, outputs), got {line!r}")
    n_in, n_out = len(inputs), len(outputs)
    tokens = body.replace(",", " ").split()
    if len(tokens) != n_in + n_out or (len(parts) == 2 and len(parts[0].split()) != n_in):
        raise _error(lineno, f"a rule needs {n_in} input and {n_out} output indices, "
                             f"got {line!r}")
    nums = [_integer(t, lineno, "a rule index") for t in tokens]
    weight = _number(weight.strip(), lineno, "the rule weight")
    if not 0.0 <= weight <= 1.0:
        raise _error(lineno, f"the rule weight must be in [0, 1], got {weight:g}")
    conn = _integer(conn, lineno, "the connection (1 = AND, 2 = OR)", low=1, high=2)
    ante, cons = {}, {}
    for kind, variables, indices, store in (("input", inputs, nums[:n_in], ante),
                                            ("output", outputs, nums[n_in:], cons)):
        for var, k in zip(variables, indices):
            if abs(k) > len(var.terms):
                raise _error(lineno, f"the rule names term {abs(k)} of {kind} {var.name!r}, "
                                     f"which has {len(var.terms)} terms")
            if k < 0 and kind == "output":
                raise _error(lineno, "negated consequents are not supported")
            if k != 0:
                label = var.labels[abs(k) - 1]
                store[var.name] = label if k > 0 else f"not {label}"
    if not ante or not cons:
        raise _error(lineno, f"the rule names no {'input' if not ante else 'output'} term")
    return Rule(ante, cons, weight=weight, connective="and" if conn == 1 else "or")


def parse_fis(text):
    """Build a :class:`MamdaniSystem` from the text of a ``.fis`` file.

    Parameters
    ----------
    text : str
        File contents.

    Returns
    -------
    MamdaniSystem

    Raises
    ------
    TypeError
        If `text` is not a string (use :func:`read_fis` for a path).
    ValueError
        For a non-Mamdani system, an unsupported method or membership type,
        or malformed content; the message starts with ``line N:``.
    """
    if not isinstance(text, str):
        raise TypeError(f"parse_fis takes the text of a .fis file (str), got "
                        f"{type(text).__name__}; use read_fis(path) to read a file")
    sections = _sections(text)
    sys_line, sys_lines = sections.get(("System", 0), (1, []))
    system = _key_values(sys_lines, "System")
    type_line, kind = system.get("Type", (sys_line, "'mamdani'"))
    if _unquote(kind).lower() != "mamdani":
        raise _error(type_line, f"only Type='mamdani' is supported, got {kind}")
    methods = {}
    for key, accepted in _METHODS.items():
        lineno, value = system.get(key, (sys_line, accepted[0]))
        methods[key] = _unquote(value)
        if methods[key] not in accepted:
            raise _error(lineno, f"{key}={value} is not supported; accepted: {accepted}")
    samples = system.get("NumSamplePoints", (sys_line, str(_DEFAULT_SAMPLES)))
    samples = _integer(samples[1], samples[0], "NumSamplePoints", low=2)
    names, variables = set(), {}
    for kind in ("Input", "Output"):
        found = sorted(k[1] for k in sections if k[0] == kind)
        if found != list(range(1, len(found) + 1)):
            missing = min(set(range(1, len(found) + 2)) - set(found))
            line = sections[(kind, max(found))][0] if found else sys_line
            raise _error(line, f"[{kind}{missing}] is missing")
        variables[kind] = [_variable(f"{kind}{i}", *sections[(kind, i)], names) for i in found]
        if not found:
            raise _error(sys_line, f"the file defines no [{kind}1] section")
    inputs, outputs = variables["Input"], variables["Output"]
    rules_line, rule_lines = sections.get(("Rules", 0), (len(text.splitlines()) or 1, []))
    rules = [_rule(lineno, line, inputs, outputs) for lineno, line in rule_lines]
    if not rules:
        raise _error(rules_line, "the file defines no rules ([Rules] is missing or empty)")
    for key, count in (("NumInputs", len(inputs)), ("NumOutputs", len(outputs)),
                       ("NumRules", len(rules))):
        if key in system and _integer(system[key][1], system[key][0], key) != count:
            raise _error(system[key][0], f"{key}={system[key][1]} but the file defines {count}")
    try:
        with np.errstate(over="raise", divide="raise", invalid="raise"):
            return MamdaniSystem(inputs, outputs, RuleBase(rules),
                                 and_method=methods["AndMethod"], or_method=methods["OrMethod"],
                                 implication=methods["ImpMethod"],
                                 aggregation=methods["AggMethod"],
                                 defuzzification=methods["DefuzzMethod"],
                                 name=_unquote(system.get("Name", (0, "'fis'"))[1]),
                                 num_sample_points=samples)
    except (ValueError, TypeError, ArithmeticError) as exc:
        raise _error(sys_line, f"cannot build the system: {exc}") from None


def read_fis(path):
    """Read a MATLAB ``.fis`` file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    MamdaniSystem

    Raises
    ------
    TypeError
        If ``path`` is not a string or path-like (an integer would be taken
        for an open file descriptor).
    ValueError
        If the file is not UTF-8 text, or as :func:`parse_fis` (the message
        names the file and the line).
    OSError
        If the file cannot be read (missing, a directory, no permission).
    """
    path = _check_path(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError as error:
        raise ValueError(f"path {os.fspath(path)!r} is not UTF-8 text: {error}") from None
    try:
        return parse_fis(text)
    except ValueError as error:     # the same message, naming the file
        raise ValueError(f".fis file {os.fspath(path)!r}, {error}") from None


def _check_path(path, argument="path"):
    """``path`` if it is a string or path-like; ``TypeError`` naming ``argument`` else."""
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{argument} must be a string or path-like, got {path!r}")
    if isinstance(os.fspath(path), bytes) or not os.fspath(path):
        raise ValueError(f"{argument} must be a non-empty text path, got {path!r}")
    return path


def _num(v):
    return f"{v:.17g}"


def format_fis(system):
    """The ``.fis`` text of a :class:`MamdaniSystem` (inverse of :func:`parse_fis`).

    Numbers are written with 17 significant digits, so a round trip is exact.
    ``NumSamplePoints`` is written only when it is not MATLAB's default 101.

    Parameters
    ----------
    system : MamdaniSystem
        The system to write.

    Returns
    -------
    str
        The file contents.
    """
    if not isinstance(system, MamdaniSystem):
        raise TypeError(f"system must be a MamdaniSystem, got {type(system).__name__}")
    out = ["[System]", f"Name='{system.name}'", "Type='mamdani'", "Version=2.0",
           f"NumInputs={len(system.inputs)}", f"NumOutputs={len(system.outputs)}",
           f"NumRules={len(system.rules)}", f"AndMethod='{system.and_method}'",
           f"OrMethod='{system.or_method}'", f"ImpMethod='{system.implication}'",
           f"AggMethod='{system.aggregation}'", f"DefuzzMethod='{system.defuzzification}'"]
    if system.num_sample_points != _DEFAULT_SAMPLES:
        out.append(f"NumSamplePoints={system.num_sample_points}")
    for kind, variables in (("Input", system.inputs), ("Output", system.outputs)):
        for i, var in enumerate(variables, 1):
            out += ["", f"[{kind}{i}]", f"Name='{var.name}'",
                    f"Range=[{_num(var.universe[0])} {_num(var.universe[1])}]",
                    f"NumMFs={len(var.terms)}"]
            for k, (label, mf) in enumerate(var.terms.items(), 1):
                params = " ".join(_num(p) for p in mf.params)
                out.append(f"MF{k}='{label}':'{mf.fis_type}',[{params}]")
    out += ["", "[Rules]"]
    ante, cons, weight, is_or = system.rules.compile(system.inputs, system.outputs)
    for a, c, w, o in zip(ante, cons, weight, is_or):
        out.append(f"{' '.join(map(str, a))}, {' '.join(map(str, c))} "
                   f"({_num(w)}) : {2 if o else 1}")
    return "\n".join(out) + "\n"


def write_fis(system, path):
    """Write a :class:`MamdaniSystem` to a MATLAB ``.fis`` file.

    Parameters
    ----------
    system : MamdaniSystem
    path : str or path-like

    Raises
    ------
    TypeError
        If ``system`` is not a :class:`MamdaniSystem` or ``path`` is not a
        string or path-like.
    OSError
        If the file cannot be written.
    """
    text = format_fis(system)           # checks the system before the file is touched
    with open(_check_path(path), "w", encoding="utf-8") as fh:
        fh.write(text)

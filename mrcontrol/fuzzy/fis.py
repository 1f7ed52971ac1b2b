"""Read and write MATLAB Fuzzy Logic Toolbox ``.fis`` files (Mamdani subset).

Supported: ``Type='mamdani'``; membership functions ``trimf``, ``trapmf``,
``gaussmf``; ``AndMethod`` min/prod, ``OrMethod`` max/probor, ``ImpMethod``
min/prod, ``AggMethod`` max/sum, ``DefuzzMethod``
centroid/bisector/mom/som/lom.  A rule line ``i1 i2 ..., o1 ... (w) : c``
lists 1-based term indices of the inputs (0 = don't care, negative = NOT)
and outputs, the weight ``w`` and the connection ``c`` (1 = AND, 2 = OR).

The file layout (``[System]``, ``[Input1]``..., ``[Output1]``...,
``[Rules]``, ``key=value`` lines, ``MFk='label':'type',[params]``) is the
one written by MATLAB's ``writefis`` for version 2.0 files.
"""

import re

from .inference import MamdaniSystem
from .membership import Gaussian, Trapezoidal, Triangular
from .rules import Rule, RuleBase
from .variables import LinguisticVariable

__all__ = ["read_fis", "write_fis", "parse_fis", "format_fis"]

_MF_TYPES = {"trimf": (Triangular, 3), "trapmf": (Trapezoidal, 4), "gaussmf": (Gaussian, 2)}
_METHODS = {"AndMethod": ("min", "prod"), "OrMethod": ("max", "probor"),
            "ImpMethod": ("min", "prod"), "AggMethod": ("max", "sum"),
            "DefuzzMethod": ("centroid", "bisector", "mom", "som", "lom")}
_MF_LINE = re.compile(r"^MF(\d+)\s*=\s*'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]\s*$")
_RULE_LINE = re.compile(r"^([-\d\s.,]+?)\s*\(\s*([\d.eE+-]+)\s*\)\s*:\s*(\d+)\s*$")


def _unquote(value):
    value = value.strip()
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1]
    return value


def _sections(text):
    sections, current = [], None
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(("%", "#")):
            continue
        if line.startswith("[") and line.endswith("]"):
            current = (line[1:-1].strip(), [])
            sections.append(current)
        elif current is None:
            raise ValueError(f"line {lineno}: content before the first [Section]: {raw!r}")
        else:
            current[1].append((lineno, line))
    return sections


def _variable(name, lines):
    keys, mfs = {}, {}
    for lineno, line in lines:
        m = _MF_LINE.match(line)
        if m:
            idx, label, kind, params = m.groups()
            if kind not in _MF_TYPES:
                raise ValueError(f"line {lineno}: membership type {kind!r} not supported; "
                                 f"accepted: {sorted(_MF_TYPES)}")
            cls, n = _MF_TYPES[kind]
            values = [float(v) for v in params.replace(",", " ").split()]
            if len(values) != n:
                raise ValueError(f"line {lineno}: {kind} needs {n} parameters, got {values}")
            mfs[int(idx)] = (label, cls(*values))
        elif "=" in line:
            k, v = line.split("=", 1)
            keys[k.strip()] = v.strip()
        else:
            raise ValueError(f"line {lineno}: cannot read {line!r}")
    try:
        var_name = _unquote(keys["Name"])
        lo, hi = (float(v) for v in keys["Range"].strip("[]").replace(",", " ").split())
    except (KeyError, ValueError):
        raise ValueError(f"[{name}] needs Name= and Range=[lo hi]") from None
    n = int(keys.get("NumMFs", len(mfs)))
    if sorted(mfs) != list(range(1, n + 1)):
        raise ValueError(f"[{name}] declares NumMFs={n} but defines MF{sorted(mfs)}")
    return LinguisticVariable(var_name, (lo, hi), {mfs[i][0]: mfs[i][1] for i in sorted(mfs)})


def _rule(lineno, line, inputs, outputs):
    m = _RULE_LINE.match(line)
    if not m:
        raise ValueError(f"line {lineno}: cannot read rule {line!r}")
    body, weight, conn = m.groups()
    nums = [int(float(v)) for v in body.replace(",", " ").split()]
    if len(nums) != len(inputs) + len(outputs):
        raise ValueError(f"line {lineno}: rule needs {len(inputs)} input and "
                         f"{len(outputs)} output indices, got {nums}")
    if conn not in ("1", "2"):
        raise ValueError(f"line {lineno}: connection must be 1 (AND) or 2 (OR), got {conn}")
    ante, cons = {}, {}
    for var, k in zip(inputs, nums[:len(inputs)]):
        if k != 0:
            label = var.labels[abs(k) - 1]
            ante[var.name] = label if k > 0 else f"not {label}"
    for var, k in zip(outputs, nums[len(inputs):]):
        if k < 0:
            raise ValueError(f"line {lineno}: negated consequents are not supported")
        if k > 0:
            cons[var.name] = var.labels[k - 1]
    return Rule(ante, cons, weight=float(weight), connective="and" if conn == "1" else "or")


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
    ValueError
        For a non-Mamdani system, an unsupported method or membership type,
        or malformed content (the message names the line).
    """
    sections = _sections(text)
    system = dict((k.strip(), v.strip()) for _, line in
                  next((s[1] for s in sections if s[0] == "System"), [])
                  for k, v in [line.split("=", 1)])
    if _unquote(system.get("Type", "'mamdani'")).lower() != "mamdani":
        raise ValueError(f"only Type='mamdani' is supported, got {system.get('Type')}")
    methods = {}
    for key, accepted in _METHODS.items():
        value = _unquote(system.get(key, f"'{accepted[0]}'"))
        if value not in accepted:
            raise ValueError(f"{key}={value!r} is not supported; accepted: {accepted}")
        methods[key] = value
    inputs = [_variable(n, lines) for n, lines in sections if n.startswith("Input")]
    outputs = [_variable(n, lines) for n, lines in sections if n.startswith("Output")]
    rule_lines = next((s[1] for s in sections if s[0] == "Rules"), [])
    rules = [_rule(lineno, line, inputs, outputs) for lineno, line in rule_lines]
    for key, count in (("NumInputs", len(inputs)), ("NumOutputs", len(outputs)),
                       ("NumRules", len(rules))):
        if key in system and int(system[key]) != count:
            raise ValueError(f"{key}={system[key]} but the file defines {count}")
    return MamdaniSystem(inputs, outputs, RuleBase(rules), and_method=methods["AndMethod"],
                         or_method=methods["OrMethod"], implication=methods["ImpMethod"],
                         aggregation=methods["AggMethod"],
                         defuzzification=methods["DefuzzMethod"],
                         name=_unquote(system.get("Name", "'fis'")))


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
    ValueError
        See :func:`parse_fis`.
    """
    with open(path, encoding="utf-8") as fh:
        return parse_fis(fh.read())


def _num(v):
    return f"{v:.17g}"


def format_fis(system):
    """The ``.fis`` text of a :class:`MamdaniSystem` (inverse of :func:`parse_fis`).

    Numbers are written with 17 significant digits, so a round trip is exact.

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
    """
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(format_fis(system))

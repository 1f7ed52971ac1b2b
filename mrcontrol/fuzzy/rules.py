"""Fuzzy rules and rule bases (from rule lists or from a two-input table)."""

import numpy as np

from ..blocks.checks import choice, mapping, real, sequence

__all__ = ["Rule", "RuleBase"]

_CONNECTIVES = ("and", "or")


def _parse_label(label, argument="label"):
    """Return ``(label, negated)`` for ``'PS'`` or ``'not PS'``; errors name ``argument``."""
    if not isinstance(label, str):
        raise TypeError(f"{argument}: term labels must be strings, got {label!r}")
    words = label.split()
    if len(words) == 2 and words[0].lower() == "not":
        return words[1], True
    if len(words) != 1:
        raise ValueError(f"{argument}: cannot read term label {label!r} (use 'LABEL' or "
                         "'not LABEL')")
    return words[0], False


class Rule:
    """One Mamdani rule: ``IF x1 is A (and|or) x2 is B, THEN y is C``.

    Parameters
    ----------
    antecedent : dict of str to str
        Input variable name -> term label.  A label ``'not A'`` negates the
        clause (membership ``1 - mu``).  Inputs not named are "don't care".
    consequent : dict of str to str
        Output variable name -> term label.
    weight : float, optional
        Rule weight in ``[0, 1]`` multiplying the firing strength (default 1).
    connective : {'and', 'or'}, optional
        How the clauses are combined (default ``'and'``).

    Raises
    ------
    ValueError
        If the weight is outside ``[0, 1]``, the connective is unknown, or the
        antecedent / consequent is empty.

    Examples
    --------
    >>> Rule({"v_s": "NL", "v_rel": "NL"}, {"C": "PL"})
    Rule(IF v_s is NL and v_rel is NL THEN C is PL)
    """

    def __init__(self, antecedent, consequent, weight=1.0, connective="and"):
        antecedent = mapping(antecedent, "antecedent")
        consequent = mapping(consequent, "consequent")
        if not antecedent:
            raise ValueError("antecedent must name at least one input")
        if not consequent:
            raise ValueError("consequent must name at least one output")
        for part, name in ((antecedent, "antecedent"), (consequent, "consequent")):
            if not all(isinstance(k, str) and k for k in part):
                raise TypeError(f"{name} must be keyed by variable names (strings), got "
                                f"{list(part)!r}")
        for label in consequent.values():
            if _parse_label(label, "consequent")[1]:
                raise ValueError(f"consequent: negated consequents are not supported: "
                                 f"{label!r}")
        for label in antecedent.values():
            _parse_label(label, "antecedent")
        self.antecedent = antecedent
        self.consequent = consequent
        self.weight = real(weight, "weight", low=0.0, high=1.0)
        self.connective = choice(connective, "connective", _CONNECTIVES)

    def __repr__(self):
        ante = f" {self.connective} ".join(f"{k} is {v}" for k, v in self.antecedent.items())
        cons = ", ".join(f"{k} is {v}" for k, v in self.consequent.items())
        w = "" if self.weight == 1.0 else f" (weight {self.weight:g})"
        return f"Rule(IF {ante} THEN {cons}{w})"

    def __eq__(self, other):
        return isinstance(other, Rule) and (
            (self.antecedent, self.consequent, self.weight, self.connective)
            == (other.antecedent, other.consequent, other.weight, other.connective))

    __hash__ = None


class RuleBase:
    """An ordered list of :class:`Rule`.

    Parameters
    ----------
    rules : iterable of Rule

    Examples
    --------
    >>> rb = RuleBase.from_table([["P", "Z"], ["Z", "N"]], "e", ["N", "P"],
    ...                          "de", ["N", "P"], "u")
    >>> len(rb)
    4
    """

    def __init__(self, rules):
        rules = sequence(rules, "rules")
        for r in rules:
            if not isinstance(r, Rule):
                raise TypeError(f"rules: a RuleBase takes Rule objects, got {r!r}")
        if not rules:
            raise ValueError("rules: a rule base needs at least one rule")
        self.rules = rules

    def __len__(self):
        return len(self.rules)

    def __iter__(self):
        return iter(self.rules)

    def __getitem__(self, i):
        return self.rules[i]

    def __repr__(self):
        return "RuleBase([\n  " + ",\n  ".join(map(repr, self.rules)) + "\n])"

    @classmethod
    def from_table(cls, table, row_var, row_labels, col_var, col_labels, out_var):
        """Rule base from a two-input table such as the paper's Table 2.

        Parameters
        ----------
        table : sequence of sequences of str or None
            ``table[i][j]`` is the output label when `row_var` is
            ``row_labels[i]`` and `col_var` is ``col_labels[j]`` (AND); None or
            ``''`` means no rule for that cell.
        row_var, col_var, out_var : str
            Variable names.
        row_labels, col_labels : sequence of str
            Labels of the rows and columns.

        Returns
        -------
        RuleBase
            Rules in row-major order (the paper's numbering 1..25).

        Raises
        ------
        ValueError
            If the table shape does not match the labels.
        """
        row_labels, col_labels = list(row_labels), list(col_labels)
        table = [list(row) for row in table]
        if len(table) != len(row_labels) or any(len(r) != len(col_labels) for r in table):
            raise ValueError(
                f"table must be {len(row_labels)} x {len(col_labels)} to match the labels")
        rules = [Rule({row_var: rl, col_var: cl}, {out_var: table[i][j]})
                 for i, rl in enumerate(row_labels) for j, cl in enumerate(col_labels)
                 if table[i][j] not in (None, "")]
        return cls(rules)

    def to_table(self, row_var, row_labels, col_var, col_labels, out_var):
        """Inverse of :meth:`from_table` (cells without a rule are None)."""
        row_labels, col_labels = list(row_labels), list(col_labels)
        table = [[None] * len(col_labels) for _ in row_labels]
        for r in self.rules:
            if set(r.antecedent) == {row_var, col_var} and out_var in r.consequent:
                i = row_labels.index(r.antecedent[row_var])
                j = col_labels.index(r.antecedent[col_var])
                table[i][j] = r.consequent[out_var]
        return table

    def compile(self, inputs, outputs):
        """Index arrays in MATLAB ``.fis`` convention.

        Parameters
        ----------
        inputs, outputs : sequence of LinguisticVariable

        Returns
        -------
        antecedent : ndarray of int, shape (n_rules, n_inputs)
            1-based term index, 0 for don't care, negative for NOT.
        consequent : ndarray of int, shape (n_rules, n_outputs)
            1-based term index, 0 if the rule does not set that output.
        weight : ndarray, shape (n_rules,)
        is_or : ndarray of bool, shape (n_rules,)

        Raises
        ------
        ValueError
            If a rule names an unknown variable or term.
        """
        in_names = [v.name for v in inputs]
        out_names = [v.name for v in outputs]
        ante = np.zeros((len(self.rules), len(inputs)), dtype=int)
        cons = np.zeros((len(self.rules), len(outputs)), dtype=int)
        for r, rule in enumerate(self.rules):
            for name, label in rule.antecedent.items():
                if name not in in_names:
                    raise ValueError(f"rule {r + 1} names unknown input {name!r}; "
                                     f"accepted: {in_names}")
                i = in_names.index(name)
                label, neg = _parse_label(label)
                k = inputs[i].index(label) + 1
                ante[r, i] = -k if neg else k
            for name, label in rule.consequent.items():
                if name not in out_names:
                    raise ValueError(f"rule {r + 1} names unknown output {name!r}; "
                                     f"accepted: {out_names}")
                o = out_names.index(name)
                cons[r, o] = outputs[o].index(label) + 1
        weight = np.array([r.weight for r in self.rules])
        is_or = np.array([r.connective == "or" for r in self.rules])
        return ante, cons, weight, is_or

"""MATLAB parity: evalfis's sampled output (NumSamplePoints) and MATLAB-written .fis files."""

import numpy as np
import pytest

from mrcontrol.fuzzy import Gaussian2, format_fis, parse_fis
from mrcontrol.paper import paper_fuzzy_system

# MATLAB's shipped tipper example, in the layout MATLAB writes (no NumSamplePoints key,
# as in every file older MATLAB versions wrote).
TIPPER = """\
[System]
Name='tipper'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=3
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 5]
MF3='excellent':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=3
MF1='cheap':'trimf',[0 5 10]
MF2='average':'trimf',[10 15 20]
MF3='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (1) : 1
3 2, 3 (1) : 2
"""

# Hand-written in MATLAB's format (an old file: no Version, no NumSamplePoints): Gaussian
# and two-sided Gaussian inputs, OR rules (connection 2), NOT, don't care, rule weights.
RICH = """\
[System]
Name='rich'
Type='mamdani'
NumInputs=2
NumOutputs=1
NumRules=5
AndMethod='prod'
OrMethod='probor'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='a'
Range=[-1 1]
NumMFs=3
MF1='lo':'gaussmf',[0.35 -1]
MF2='mid':'gauss2mf',[0.2 -0.1 0.3 0.2]
MF3='hi':'gaussmf',[0.35 1]

[Input2]
Name='b'
Range=[0 4]
NumMFs=2
MF1='small':'trapmf',[0 0 1 3]
MF2='large':'trimf',[1 4 7]

[Output1]
Name='y'
Range=[-2 2]
NumMFs=4
MF1='neg':'trapmf',[-2 -2 -1.5 -0.5]
MF2='zero':'trimf',[-1 0 1]
MF3='pos':'gaussmf',[0.4 1.2]
MF4='big':'gauss2mf',[0.2 1.6 0.3 1.8]

[Rules]
1 1, 4 (1) : 1
-2 2, 3 (0.8) : 2
2 0, 2 (0.6) : 1
3 -1, 1 (1) : 2
0 2, 2 (0.3) : 1
"""


# ---------------------------------------------------------------- independent reference
def _mf(kind, p, x):
    """MATLAB's membership functions, written from their documented formulas."""
    x = np.asarray(x, dtype=float)
    if kind == "gaussmf":
        return np.exp(-((x - p[1]) ** 2) / (2 * p[0] ** 2))
    if kind == "gauss2mf":
        left = np.where(x <= p[1], np.exp(-((x - p[1]) ** 2) / (2 * p[0] ** 2)), 1.0)
        right = np.where(x >= p[3], np.exp(-((x - p[3]) ** 2) / (2 * p[2] ** 2)), 1.0)
        return left * right
    if kind == "trimf":
        p = [p[0], p[1], p[1], p[2]]
    a, b, c, d = p
    up = np.where(x >= a, 1.0, 0.0) if a == b else (x - a) / (b - a)
    down = np.where(x <= d, 1.0, 0.0) if c == d else (d - x) / (d - c)
    return np.clip(np.minimum(np.minimum(up, down), 1.0), 0.0, None)


def _read(text):
    """Ranges, terms, rules and methods read with a few lines of string handling."""
    variables, rules, system, cur = [], [], {}, None
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("[Input") or line.startswith("[Output"):
            cur = {"io": line[1:-1].rstrip("0123456789"), "mfs": []}
            variables.append(cur)
        elif line == "[Rules]":
            cur = "rules"
        elif line.startswith("Range"):
            cur["range"] = [float(v) for v in line.split("[")[1].rstrip("]").split()]
        elif line.startswith("MF"):
            kind = line.split(":")[1].split(",")[0].strip("'")
            cur["mfs"].append((kind, [float(v) for v in line.split("[")[1].rstrip("]").split()]))
        elif cur == "rules" and line:
            body, conn = line.split(":")
            idx, weight = body.split("(")
            rules.append(([int(v) for v in idx.replace(",", " ").split()],
                          float(weight.strip(" )")), int(conn)))
        elif "=" in line and cur is None:
            k, v = line.split("=")
            system[k] = v.strip("'")
    return ([v for v in variables if v["io"] == "Input"],
            [v for v in variables if v["io"] == "Output"][0], rules, system)


def _evalfis(text, x, n_points, method="centroid"):
    """MATLAB's evalfis for one input vector `x`, as its documentation describes it."""
    inputs, output, rules, system = _read(text)
    and_op = np.minimum if system["AndMethod"] == "min" else np.multiply
    or_op = np.maximum if system["OrMethod"] == "max" else (lambda p, q: p + q - p * q)
    y = np.linspace(*output["range"], n_points)
    agg = np.zeros(n_points)
    for idx, weight, conn in rules:
        clauses = []
        for var, xi, k in zip(inputs, x, idx):
            if k == 0:
                continue
            mu = float(_mf(*var["mfs"][abs(k) - 1], xi))
            clauses.append(1.0 - mu if k < 0 else mu)
        strength = clauses[0]
        for c in clauses[1:]:
            strength = (and_op if conn == 1 else or_op)(strength, c)
        strength *= weight
        term = _mf(*output["mfs"][idx[-1] - 1], y)
        implied = (np.minimum(strength, term) if system["ImpMethod"] == "min"
                   else strength * term)
        agg = np.maximum(agg, implied) if system["AggMethod"] == "max" else agg + implied
    if agg.sum() == 0:
        return 0.5 * sum(output["range"])
    if method == "centroid":
        return float((agg * y).sum() / agg.sum())
    at_max = y[agg == agg.max()]
    return float({"mom": at_max.mean(), "som": at_max.min(), "lom": at_max.max()}[method])


# ---------------------------------------------------------------- tests
def test_matlab_tipper_published_outputs():
    # evalfis(readfis("tipper"), ...) as printed in MATLAB's documentation and answers
    fis = parse_fis(TIPPER)
    assert fis.num_sample_points == 101
    for x, matlab in (((2, 1), 7.0169), ((4, 5), 14.4585), ((7, 8), 20.3414),
                      ((1, 2), 5.5586)):
        assert fis.evaluate(*x, sample_points=fis.num_sample_points) == pytest.approx(
            matlab, abs=5e-5)
        assert fis.evaluate(*x, sample_points=101) == pytest.approx(
            _evalfis(TIPPER, x, 101), abs=1e-12)
    # the exact default differs from the sampled one by the sampling error
    assert abs(fis.evaluate(2, 1) - 7.0169) > 1e-3


@pytest.mark.parametrize("text", [TIPPER, RICH])
@pytest.mark.parametrize("n_points", [101, 51, 2])
def test_sampled_centroid_matches_the_discrete_formula(text, n_points):
    fis = parse_fis(text)
    rng = np.random.default_rng(n_points)
    pts = np.array([rng.uniform(*v.universe, 40) for v in fis.inputs])
    got = fis.evaluate(*pts, sample_points=n_points)
    ref = [_evalfis(text, col, n_points) for col in pts.T]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("swap", [("ImpMethod='min'", "ImpMethod='prod'"),
                                  ("AggMethod='max'", "AggMethod='sum'"),
                                  ("AndMethod='prod'", "AndMethod='min'")])
def test_sampled_other_operators(swap):
    text = RICH.replace(*swap)
    fis = parse_fis(text)
    rng = np.random.default_rng(1)
    pts = np.array([rng.uniform(*v.universe, 25) for v in fis.inputs])
    np.testing.assert_allclose(fis.evaluate(*pts, sample_points=101),
                               [_evalfis(text, col, 101) for col in pts.T], rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", ["mom", "som", "lom"])
def test_sampled_maximum_methods(method):
    fis = parse_fis(TIPPER)
    rng = np.random.default_rng(2)
    pts = np.array([rng.uniform(0, 10, 25) for _ in fis.inputs])
    np.testing.assert_allclose(fis.evaluate(*pts, sample_points=101, method=method),
                               [_evalfis(TIPPER, col, 101, method) for col in pts.T],
                               rtol=0, atol=1e-12)


def test_matlab_file_features_are_read():
    fis = parse_fis(RICH)
    assert fis.inputs[0].terms["mid"] == Gaussian2(0.2, -0.1, 0.3, 0.2)
    rules = list(fis.rules)
    assert rules[1].connective == "or" and rules[1].weight == 0.8
    assert rules[1].antecedent == {"a": "not mid", "b": "large"}
    assert rules[2].antecedent == {"a": "mid"}                         # 0 = don't care
    assert (fis.and_method, fis.or_method) == ("prod", "probor")
    # the default stays exact (piecewise-linear output): finer sampling converges to it
    tipper, x = parse_fis(TIPPER), (2.7, 6.1)
    assert abs(tipper.evaluate(*x, sample_points=101) - tipper.evaluate(*x)) > 1e-4
    assert tipper.evaluate(*x, sample_points=300001) == pytest.approx(tipper.evaluate(*x),
                                                                      abs=1e-8)


def test_gauss2mf_shapes():
    plateau = Gaussian2(0.5, 0.0, 0.5, 1.0)
    assert plateau([0.0, 0.5, 1.0]).tolist() == [1.0, 1.0, 1.0]
    assert plateau(-0.5) == pytest.approx(np.exp(-0.5))
    crossed = Gaussian2(0.5, 1.0, 0.5, 0.0)           # c1 > c2: MATLAB's product, below 1
    assert crossed(0.5) == pytest.approx(np.exp(-0.5) ** 2)
    with pytest.raises(ValueError, match="sigma2 must be > 0"):
        Gaussian2(1.0, 0.0, 0.0, 1.0)


def test_num_sample_points_round_trip_and_paper_system():
    text = TIPPER.replace("DefuzzMethod='centroid'", "DefuzzMethod='centroid'\n"
                                                     "NumSamplePoints=51")
    fis = parse_fis(text)
    assert fis.num_sample_points == 51
    assert "NumSamplePoints=51" in format_fis(fis)
    assert parse_fis(format_fis(fis)).num_sample_points == 51
    assert "NumSamplePoints" not in format_fis(parse_fis(TIPPER))   # default not written
    paper = paper_fuzzy_system()
    x = (0.3, -0.2)
    assert paper.evaluate(*x, sample_points=101) == pytest.approx(
        _evalfis(format_fis(paper), x, 101), abs=1e-12)


def test_sample_points_validation_and_empty_set():
    fis = parse_fis(TIPPER)
    with pytest.raises(ValueError, match="sample_points must be an integer >= 2"):
        fis.evaluate(1.0, 1.0, sample_points=1)
    for bad in (2.5, "101", True):
        with pytest.raises(TypeError, match="sample_points must be an integer"):
            fis.evaluate(1.0, 1.0, sample_points=bad)
    with pytest.raises(ValueError, match="method"):
        fis.evaluate(1.0, 1.0, sample_points=101, method="bisector")
    with pytest.raises(ValueError, match="NumSamplePoints must be >= 2"):
        parse_fis(TIPPER.replace("Version=2.0", "NumSamplePoints=1"))
    # no rule fires (every weight 0): the midpoint of the output range, as MATLAB
    silent = parse_fis(TIPPER.replace("(1) :", "(0) :"))
    assert silent.evaluate(5.0, 5.0, sample_points=101) == 15.0
    assert np.isnan(fis.evaluate(np.array([np.nan, 1.0]), 1.0, sample_points=101,
                                 nan="propagate")[0])

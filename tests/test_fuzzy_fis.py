"""MATLAB .fis reading and writing."""

import math

import numpy as np
import pytest

from mrcontrol.fuzzy import (
    Gaussian,
    LinguisticVariable,
    MamdaniSystem,
    Rule,
    Trapezoidal,
    Triangular,
    format_fis,
    parse_fis,
    read_fis,
    write_fis,
)
from mrcontrol.paper import paper_fuzzy_system

# Written by hand from the published layout of MATLAB's version-2.0 .fis files
# (the water-tank example's structure, with a weight and an OR rule added).
TANK = """\
% comment lines are ignored
[System]
Name='tank'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=4
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='level'
Range=[-1 1]
NumMFs=3
MF1='high':'gaussmf',[0.3 -1]
MF2='okay':'gaussmf',[0.3 0]
MF3='low':'gaussmf',[0.3 1]

[Input2]
Name='rate'
Range=[-0.1 0.1]
NumMFs=3
MF1='negative':'trapmf',[-0.1 -0.1 -0.06 0]
MF2='none':'trimf',[-0.05 0 0.05]
MF3='positive':'trapmf',[0 0.06 0.1 0.1]

[Output1]
Name='valve'
Range=[-1 1]
NumMFs=3
MF1='close':'trimf',[-1 -0.6 -0.2]
MF2='no_change':'trimf',[-0.2 0 0.2]
MF3='open':'trimf',[0.2 0.6 1]

[Rules]
2 0, 2 (1) : 1
3 0, 3 (1) : 1
1 0, 1 (1) : 1
-2 3, 1 (0.5) : 2
"""


def test_hand_written_file_structure():
    fis = parse_fis(TANK)
    assert fis.name == "tank" and fis.input_names == ["level", "rate"]
    assert fis.inputs[0].terms["okay"] == Gaussian(0.3, 0.0)
    assert fis.inputs[1].terms["negative"] == Trapezoidal(-0.1, -0.1, -0.06, 0.0)
    assert fis.outputs[0].terms["open"] == Triangular(0.2, 0.6, 1.0)
    last = fis.rules[3]
    assert last.antecedent == {"level": "not okay", "rate": "positive"}
    assert last.connective == "or" and last.weight == 0.5
    assert fis.rules[0].antecedent == {"level": "okay"}   # 0 = don't care


def test_hand_written_file_values():
    fis = parse_fis(TANK)
    # level 1 (low = 1, okay = high-ish tiny), rate 0: rule 4 fires 0.5 * max(1 - okay, 0)
    okay = math.exp(-0.5 * (1 / 0.3) ** 2)
    high = math.exp(-0.5 * (2 / 0.3) ** 2)
    c_close = max(high, 0.5 * (1 - okay))     # rules 3 and 4 both imply 'close'

    def clipped(base, c):                     # area of a triangle of this base clipped at c
        return base * c * (1 - c / 2)

    a_open, a_nc, a_close = 0.4, clipped(0.4, okay), clipped(0.8, c_close)
    # 'close' and 'open' are symmetric triangles centred at -0.6 / 0.6, 'no_change' at 0,
    # and they do not overlap, so the centroid is the area-weighted mean of the centres
    expected = (0.6 * a_open - 0.6 * a_close) / (a_open + a_nc + a_close)
    assert fis.evaluate(1.0, 0.0) == pytest.approx(expected, abs=1e-14)


def test_round_trip_paper_system(tmp_path):
    fis = paper_fuzzy_system()
    path = tmp_path / "paper.fis"
    write_fis(fis, path)
    back = read_fis(path)
    assert format_fis(back) == format_fis(fis)
    assert [r for r in back.rules] == [r for r in fis.rules]
    rng = np.random.default_rng(2)
    a, b = rng.uniform(-1, 1, (2, 200))
    np.testing.assert_array_equal(back.evaluate(a, b), fis.evaluate(a, b))


def test_round_trip_all_features():
    x = LinguisticVariable("x", (0, 1), {"a": Trapezoidal(0, 0, 0.3, 0.6),
                                         "b": Gaussian(0.1234567890123, 0.7)})
    y = LinguisticVariable("y", (-1, 1), {"n": Triangular(-1, -1, 0.1), "p": Triangular(0, 1, 1)})
    rules = [Rule({"x": "a"}, {"y": "n"}, weight=0.25), Rule({"x": "not b"}, {"y": "p"}),
             Rule({"x": "b"}, {"y": "p"}, connective="or")]
    fis = MamdaniSystem([x], [y], rules, and_method="prod", or_method="probor",
                        implication="prod", aggregation="sum", defuzzification="bisector",
                        name="all")
    back = parse_fis(format_fis(fis))
    assert format_fis(back) == format_fis(fis)
    assert (back.and_method, back.or_method, back.implication, back.aggregation,
            back.defuzzification) == ("prod", "probor", "prod", "sum", "bisector")
    assert back.inputs[0].terms["b"].params == (0.1234567890123, 0.7)
    assert back.evaluate(0.4) == fis.evaluate(0.4)


@pytest.mark.parametrize("old, new, match", [
    ("Type='mamdani'", "Type='sugeno'", "mamdani"),
    ("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'", "DefuzzMethod"),
    ("'trimf',[-0.05 0 0.05]", "'gbellmf',[1 2 3]", "gbellmf"),
    ("NumRules=4", "NumRules=5", "NumRules"),
    ("2 0, 2 (1) : 1", "2 0, -2 (1) : 1", "negated"),
])
def test_invalid_files_are_rejected(old, new, match):
    with pytest.raises(ValueError, match=match):
        parse_fis(TANK.replace(old, new))

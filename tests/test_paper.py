import json

import pytest

from mrcontrol.cli import main
from mrcontrol.metrics import improvement_percent
from mrcontrol.paper import PAPER_METRICS, PAPER_TABLE3, paper_table, paper_table_json

# Issue tolerances: 0.1 %, 0.1 %, 0.2 % and 3 % of the printed values. The
# printed values have 5, 5, 3 and 2 significant digits, which is why the
# last two tolerances are wider.
TOLERANCES = {"rms:a_p": 1e-3, "rms:a_s": 1e-3, "rms:x_p": 2e-3, "rms:seat_travel": 3e-2}

# The semi-active column depends on design choices the paper does not
# print (membership functions, scaling, damper beyond its fitted range); the
# issue asks for each printed improvement within 3 percentage points.
IMPROVEMENT_TOLERANCE = 3.0


@pytest.fixture(scope="module")
def table():
    return paper_table()


@pytest.mark.parametrize("key", list(TOLERANCES))
def test_passive_column_of_table_3(table, key):
    printed = PAPER_TABLE3["passive"][key]
    assert table.values["passive"][key] == pytest.approx(printed, rel=TOLERANCES[key])


@pytest.mark.parametrize("key", list(TOLERANCES))
def test_semi_active_improvements_of_table_3(table, key):
    ours = table.improvement("semi_active")[key]
    printed = PAPER_TABLE3["improvement_percent"][key]
    assert abs(ours - printed) <= IMPROVEMENT_TOLERANCE
    assert ours < 0     # the fuzzy car is better on every metric, as in the paper


def test_printed_improvements_follow_from_printed_rms():
    for key in TOLERANCES:
        computed = improvement_percent(PAPER_TABLE3["semi_active"][key],
                                       PAPER_TABLE3["passive"][key])
        # Printed RMS values are rounded to 4 decimals; seat travel (0.0031 vs
        # 0.0047) only to 2 significant digits.
        assert computed == pytest.approx(PAPER_TABLE3["improvement_percent"][key], abs=0.01)


def test_json_layout_is_stable(table):
    data = paper_table_json(table)
    assert list(data) == ["passive", "semi_active", "improvement_percent"]
    for column in data.values():
        assert list(column) == list(PAPER_METRICS)
    # strict JSON (finite numbers only) holding the table's own values, and the
    # percentages of the semi-active column against the passive one
    restored = json.loads(json.dumps(data, allow_nan=False))
    for key in PAPER_METRICS:
        for column in ("passive", "semi_active"):
            assert type(restored[column][key]) is float
            assert restored[column][key] == table.values[column][key]
        passive, semi = table.values["passive"][key], table.values["semi_active"][key]
        assert restored["improvement_percent"][key] == pytest.approx(
            100.0 * (semi - passive) / abs(passive), rel=1e-12)
        assert restored["improvement_percent"][key] == table.improvement("semi_active")[key]
    text = str(table)
    assert "4.0205" in text and "seat acceleration" in text and "semi_active" in text


def test_passive_only_table_has_null_columns():
    data = paper_table_json(paper_table(semi_active=None))
    assert data["semi_active"] is None and data["improvement_percent"] is None
    with pytest.raises(ValueError, match="semi_active"):
        paper_table(semi_active="fuzzy")
    with pytest.raises(ValueError, match="responses"):
        paper_table(responses={"fuzzy": None})


@pytest.mark.slow
def test_cli_paper_json_and_plots(capsys, tmp_path, table):
    # Table 3 reproduced again through the CLI, with its figures: slow.
    assert main(["paper", "--json", "--plots", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = paper_table_json(table)
    assert list(data) == list(expected)
    for column in ("passive", "semi_active", "improvement_percent"):
        for key in TOLERANCES:
            # The same deterministic simulation, printed as JSON (repr floats).
            assert data[column][key] == pytest.approx(expected[column][key], rel=1e-12)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"step_response.png", "bump_response.png", "transmissibility.png"} <= names
    for path in tmp_path.iterdir():
        assert path.stat().st_size > 10_000


def test_cli_rejects_unknown_command():
    with pytest.raises(SystemExit):
        main(["tabel"])

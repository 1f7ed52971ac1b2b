import json

import pytest

from mrcontrol import PAPER_TABLE3, paper_table, paper_table_json
from mrcontrol.cli import main

# Issue tolerances: 0.1 %, 0.1 %, 0.2 % and 3 % of the printed values. The
# printed values have 5, 5, 3 and 2 significant digits, which is why the
# last two tolerances are wider.
TOLERANCES = {"seat_acceleration": 1e-3, "sprung_acceleration": 1e-3,
              "seat_displacement": 2e-3, "seat_travel": 3e-2}


@pytest.fixture(scope="module")
def table():
    return paper_table()


@pytest.mark.parametrize("key", list(TOLERANCES))
def test_passive_column_of_table_3(table, key):
    printed = PAPER_TABLE3["passive"][key]
    assert table.values["passive"][key] == pytest.approx(printed, rel=TOLERANCES[key])


def test_json_layout_is_stable(table):
    data = paper_table_json(table)
    assert list(data) == ["passive", "semi_active", "improvement_percent"]
    assert list(data["passive"]) == list(TOLERANCES)


def test_cli_paper_json(capsys):
    assert main(["paper", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"passive", "semi_active", "improvement_percent"}
    for key, rel in TOLERANCES.items():
        assert data["passive"][key] == pytest.approx(PAPER_TABLE3["passive"][key], rel=rel)


def test_cli_paper_text_and_plots(capsys, tmp_path):
    assert main(["paper", "--plots", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "4.0205" in out and "seat acceleration" in out
    names = sorted(p.name for p in tmp_path.iterdir())
    assert {"step_response.png", "bump_response.png", "transmissibility.png"} <= set(names)
    for path in tmp_path.iterdir():
        assert path.stat().st_size > 10_000


def test_cli_rejects_unknown_command(capsys):
    with pytest.raises(SystemExit):
        main(["tabel"])

"""The command line: early one-line errors, --version, the setup it prints, the study hook.

The tests that expect an error replace the simulators with a function that
fails the test: the error must come before any simulation.
"""

import json

import numpy as np
import pytest

import mrcontrol
from mrcontrol.cli import main


@pytest.fixture
def no_simulation(monkeypatch):
    """Fail the test if anything is simulated."""
    def refuse(*args, **kwargs):
        pytest.fail("a simulation ran before the arguments were checked")

    for module in (mrcontrol.engine.simulation, mrcontrol.paper.table,
                   mrcontrol.studies.comparison):
        monkeypatch.setattr(module, "simulate", refuse)


def _one_line_error(capsys, *words):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"mrcontrol {mrcontrol.__version__}"


def test_paper_plots_into_an_existing_file_fails_at_once(capsys, tmp_path, no_simulation):
    target = tmp_path / "figures.png"
    target.write_text("not a directory")
    assert main(["paper", "--plots", str(target)]) == 2
    _one_line_error(capsys, "mrcontrol paper:", "--plots", "not a directory")
    inside = target / "sub"                   # a directory cannot be made inside a file
    assert main(["paper", "--plots", str(inside)]) == 2
    _one_line_error(capsys, "--plots", "cannot create")


@pytest.mark.parametrize("duration, words", [
    ("1e6", ("GiB", "larger dt")),            # the engines' memory guard, up front
    ("1e300", ("duration",)),
    ("-1", ("duration must be > 0",)),
    ("nan", ("duration must be finite",)),
    ("inf", ("duration must be finite",)),
])
def test_compare_checks_the_duration_before_simulating(capsys, no_simulation, duration,
                                                        words):
    assert main(["compare", "--controllers", "skyhook", "--duration", duration]) == 2
    _one_line_error(capsys, "mrcontrol compare:", *words)


@pytest.mark.parametrize("names, words", [
    (",", ("no controller named", "available controllers")),
    (" , ,", ("no controller named",)),
    ("skyhook,nope", ("unknown controller(s) nope", "skyhook_on_off")),
])
def test_compare_rejects_empty_or_unknown_controllers(capsys, no_simulation, names, words):
    assert main(["compare", "--controllers", names]) == 2
    _one_line_error(capsys, *words)


@pytest.mark.parametrize("metrics, words", [
    ("travel_rms", ("--metrics: unknown metric 'travel_rms'", "rms:<signal>")),
    ("rms:a_p,vdw", ("unknown metric 'vdw'", "did you mean 'vdv'")),
    (",", ("--metrics: unknown metric", "registered metrics are")),
])
def test_compare_rejects_unknown_metrics(capsys, no_simulation, metrics, words):
    assert main(["compare", "--controllers", "skyhook", "--metrics", metrics]) == 2
    _one_line_error(capsys, "mrcontrol compare:", *words)


def test_compare_tabulates_the_metrics_named(capsys):
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.6", "--json",
                 "--metrics", "peak:F_MR, rms:a_p"]) == 0
    values = json.loads(capsys.readouterr().out)["values"]
    assert list(values["skyhook"]) == ["peak:F_MR", "rms:a_p"]
    assert values["passive"]["peak:F_MR"] == 0.0          # the passive car has no MR force


@pytest.mark.parametrize("argv", [["compare", "--duration", "abc"],
                                  ["compare", "--speed", "fast"], ["tune", "nope"],
                                  ["paper", "--table"]])
def test_usage_errors_are_one_line_with_status_2(capsys, no_simulation, argv):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    _one_line_error(capsys, "mrcontrol", "--help")


def test_compare_prints_the_damper_and_the_designs(capsys):
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.6"]) == 0
    out = capsys.readouterr().out
    # One default damper: the CLI's is the Python API's (mrcontrol.compare).
    assert f"damper: {mrcontrol.ChoiPolynomialDamper()!r}" in out
    assert "controller skyhook: c_sky=3000, width=0.001" in out
    assert "controller passive: no MR damper" in out
    assert out.index("damper:") < out.index("Comparison on")          # before the table
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.6", "--json",
                 "--damper", "paper"]) == 0
    captured = capsys.readouterr()
    assert set(json.loads(captured.out)["values"]) == {"passive", "skyhook"}
    assert f"damper: {mrcontrol.paper.paper_damper()!r}" in captured.err


def test_cli_compare_and_the_python_api_give_the_same_numbers(capsys):
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.5", "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)["values"]["skyhook"]
    api = mrcontrol.compare(["skyhook"], mrcontrol.paper_step(), 0.5,
                            dt=mrcontrol.paper.PAPER_DT).table.values["skyhook"]
    for metric, value in cli.items():
        assert value == pytest.approx(api[metric], rel=1e-12), metric


def test_paper_prints_its_damper_and_controller(capsys, monkeypatch):
    calls = []

    def table(semi_active="paper", params=None, responses=None):
        calls.append(semi_active)
        values = {key: 1.0 for key in mrcontrol.paper.PAPER_METRICS}
        return mrcontrol.metrics.PerformanceTable({"passive": values, "semi_active": values},
                                          baseline="passive")

    monkeypatch.setattr(mrcontrol.paper.table, "paper_table", table)
    assert main(["paper"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"damper: {mrcontrol.paper.paper_damper()!r}\n")
    assert "controller fuzzy (paper_controller): vs_scale=0.5, vrel_scale=1, " \
           "force_scale=1500" in out
    # The loop it tabulates has that damper and design.
    assert calls[0].params["controller_vs_scale"] == 0.5


def test_study_command_is_hooked(capsys, tmp_path, no_simulation):
    assert main(["study", str(tmp_path / "missing.toml")]) == 2
    _one_line_error(capsys, "mrcontrol study:")


@pytest.mark.parametrize("argv, words", [
    (["paper", "--plots", "/proc/nonexistent"], ("--plots", "cannot create")),
    (["compare", "--output", "table.txt"], ("--output table.txt", "unknown format '.txt'",
                                            ".csv, .parquet, .json")),
    (["compare", "--output", "/proc/nonexistent/t.csv"], ("--output", "cannot write")),
    (["compare", "--duration", "0.2"], ("duration 0.2 s ends before", "starts at t = 0.5 s")),
    (["compare", "--road", "cobbles"], ("--road", "unknown road 'cobbles'", "iso8608:<class>",
                                        "A, B, C")),
    (["compare", "--road", "iso8608:Z"], ("ISO 8608 class must be one of",)),
    (["compare", "--road", "step", "--speed", "20"], ("--speed", "takes no speed")),
    (["compare", "--road", "bump", "--seeds", "1"], ("--seeds", "takes no seeds")),
    (["compare", "--road", "C", "--seeds", "4-2"], ("--seeds '4-2'", "'0-4', '3' or '0,2,5'")),
    (["compare", "--road", "C", "--speed", "-3"], ("speed must be > 0",)),
])
def test_bad_paths_and_roads_fail_before_any_simulation(capsys, no_simulation, argv, words):
    assert main(argv) == 2
    _one_line_error(capsys, *words)


def test_seeds_accept_ranges_counts_and_lists():
    from mrcontrol.cli import _parse_seeds

    assert _parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert _parse_seeds("3") == [3]
    assert _parse_seeds("0,2,5") == [0, 2, 5]
    assert _parse_seeds("1-2, 2") == [1, 2]


def test_compare_writes_the_tidy_table_of_an_iso_road(capsys, tmp_path):
    pd = pytest.importorskip("pandas")
    path = tmp_path / "results.csv"
    assert main(["compare", "--controllers", "skyhook", "--road", "iso8608:C", "--speed", "20",
                 "--duration", "0.3", "--seeds", "0,1", "--engine", "numpy",
                 "--metrics", "rms:a_p", "--output", str(path)]) == 0
    assert f"wrote {path}" in capsys.readouterr().err
    frame = pd.read_csv(path)
    assert list(frame.columns) == ["controller", "road", "road_class", "speed", "seed",
                                   "rms:a_p"]
    assert list(frame["controller"]) == ["passive", "skyhook"] * 2
    assert list(frame["seed"]) == [0, 0, 1, 1] and set(frame["road"]) == {"ISO C"}
    api = mrcontrol.compare(["skyhook"], "C", 0.3, speed=20.0, seed=1, engine="numpy",
                            metrics="rms:a_p", dt=mrcontrol.paper.PAPER_DT)
    assert frame["rms:a_p"].iloc[3] == pytest.approx(api.table.values["skyhook"]["rms:a_p"],
                                                     rel=1e-9)


@pytest.mark.parametrize("suffix", [".parquet", ".json"])
def test_the_output_suffix_picks_the_format(capsys, tmp_path, monkeypatch, suffix):
    pd = pytest.importorskip("pandas")
    result = mrcontrol.compare(["skyhook"], "C", 0.05, engine="numpy", metrics="rms:a_p")
    monkeypatch.setattr(mrcontrol.studies.comparison, "compare", lambda *a, **k: result)
    path = tmp_path / f"results{suffix}"
    assert main(["compare", "--controllers", "skyhook", "--road", "C", "--duration", "0.05",
                 "--metrics", "rms:a_p", "--output", str(path)]) == 0
    frame = pd.read_parquet(path) if suffix == ".parquet" else pd.read_json(path)
    expected = result.to_pandas()
    assert list(frame.columns) == list(expected.columns)
    assert np.allclose(frame["rms:a_p"], expected["rms:a_p"], rtol=1e-12)


def test_warnings_are_one_line_without_the_source(capsys):
    import warnings

    before = warnings.showwarning
    assert main(["compare", "--controllers", "skyhook", "--road", "E", "--speed", "30",
                 "--duration", "0.6", "--engine", "numpy", "--metrics", "rms:a_p"]) == 0
    assert warnings.showwarning is before                     # restored after main
    lines = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("warning: the tyre left the ground for "
                                                   "passive"), lines
    assert ".py:" not in lines[0] and "UserWarning" not in lines[0]


def test_damper_help_names_each_choice_once(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    start = text.index("--damper {default,paper,viscous}", text.index("options:"))
    damper_help = text[start:text.index("--metrics", start)]
    assert damper_help.count("'default'") == 1 and damper_help.count("'paper'") == 1

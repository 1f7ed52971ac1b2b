"""The command line: early one-line errors, --version, the setup it prints, the study hook.

The tests that expect an error replace the simulators with a function that
fails the test: the error must come before any simulation.
"""

import json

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
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.3", "--json",
                 "--metrics", "peak:F_MR, rms:a_p"]) == 0
    values = json.loads(capsys.readouterr().out)["values"]
    assert list(values["skyhook"]) == ["peak:F_MR", "rms:a_p"]
    assert values["passive"]["peak:F_MR"] == 0.0          # the passive car has no MR force


@pytest.mark.parametrize("argv", [["compare", "--duration", "abc"],
                                  ["compare", "--road", "cobbles"], ["tune", "nope"],
                                  ["paper", "--table"]])
def test_usage_errors_are_one_line_with_status_2(capsys, no_simulation, argv):
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    _one_line_error(capsys, "mrcontrol", "--help")


def test_compare_prints_the_damper_and_the_designs(capsys):
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.1"]) == 0
    out = capsys.readouterr().out
    # One default damper: the CLI's is the Python API's (mrcontrol.compare).
    assert f"damper: {mrcontrol.ChoiPolynomialDamper()!r}" in out
    assert "controller skyhook: c_sky=3000, width=0.001" in out
    assert "controller passive: no MR damper" in out
    assert out.index("damper:") < out.index("Comparison on")          # before the table
    assert main(["compare", "--controllers", "skyhook", "--duration", "0.1", "--json",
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

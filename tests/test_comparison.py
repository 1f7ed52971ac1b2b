import json

import control
import numpy as np
import pytest

import mrcontrol
from mrcontrol import closed_loop, compare, rms, skyhook, tune
from mrcontrol.cli import main
from mrcontrol.studies import Comparison, plot_comparison, plot_improvements

SHORT_STEP = mrcontrol.step(0.1, 0.2)


@pytest.fixture(scope="module")
def result():
    return compare(["skyhook", "constant_0A"], SHORT_STEP, 0.8)


def test_compare_tabulates_every_controller_against_the_baseline(result):
    assert isinstance(result, Comparison)
    assert result.table.columns == ["passive", "skyhook", "constant_0A"]
    assert result.table.baseline == "passive"
    for name, resp in result.responses.items():
        assert result.table.values[name]["rms:a_p"] == rms(resp, "a_p")
    change = result.improvement("skyhook")
    base = result.table.values["passive"]["rms:a_p"]
    assert change["rms:a_p"] == pytest.approx(
        100 * (result.table.values["skyhook"]["rms:a_p"] - base) / base)
    data = json.loads(result.to_json())
    assert set(data["improvement_percent"]) == {"skyhook", "constant_0A"}
    assert "RMS of suspension_travel (m)" in str(result)


def test_comparison_plots(result):
    cplt = plot_comparison(result)
    assert cplt.axes.shape == (3, 1)
    assert len(cplt.lines[1, 0]) == 3          # one seat-acceleration line each
    cplt = plot_improvements(result)
    assert isinstance(cplt, control.ControlPlot)
    assert len(cplt.axes[0, 0].patches) == 2 * len(result.table.metrics)


def test_baseline_is_added_for_a_name_or_a_dict():
    single = compare("constant_0A", SHORT_STEP, 0.3)
    assert single.table.columns == ["passive", "constant_0A"]
    named = compare({"soft": mrcontrol.constant_current(0.0)}, SHORT_STEP, 0.3)
    assert named.table.columns == ["passive", "soft"]


def test_compare_bad_input():
    with pytest.raises(ValueError, match="at least one controller"):
        compare([], SHORT_STEP, 0.5)
    with pytest.raises(ValueError, match="unknown controller 'skyhok'.*available"):
        compare(["skyhok"], SHORT_STEP, 0.5)
    with pytest.raises(ValueError, match="baseline 'ideal'"):
        compare({"a": None}, SHORT_STEP, 0.5, baseline="ideal")
    with pytest.raises(ValueError, match="duration"):
        compare(["passive"], SHORT_STEP, -1.0)
    bad = control.nlsys(None, lambda t, x, u, p: u[:1], inputs=["v_s", "v_wheel"],
                        outputs=["F_desired"], name="controller")
    with pytest.raises(ValueError, match=r"reads \['v_wheel'\].*available signals are x_p"):
        closed_loop(bad)
    wrong = control.nlsys(None, lambda t, x, u, p: u[:1], inputs=["v_s"], outputs=["force"])
    with pytest.raises(ValueError, match="'F_desired' .* or 'i_cmd'"):
        closed_loop(wrong)


def test_tune_finds_a_better_skyhook_on_a_short_road():
    result = tune(skyhook(500.0), {"c_sky": (500.0, 8000.0)}, SHORT_STEP, 0.5,
                  maxiter=2, popsize=4, seed=1)
    assert 500.0 <= result.parameters["c_sky"] <= 8000.0
    assert result.block_params == {"controller_c_sky": result.parameters["c_sky"]}
    assert result.ratios["rms:a_p"] < 1.0
    with pytest.raises(ValueError, match="has no parameter 'gain'.*c_sky"):
        tune(skyhook(), {"gain": (0, 1)}, SHORT_STEP, 0.8)
    with pytest.raises(ValueError, match="low < high"):
        tune(skyhook(), {"c_sky": (5.0, 1.0)}, SHORT_STEP, 0.8)


def test_cli_compare_json(capsys):
    assert main(["compare", "--controllers", "passive,skyhook", "--duration", "0.6",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["values"]) == {"passive", "skyhook"}
    assert main(["compare", "--controllers", "nope"]) == 2
    assert "available controllers" in capsys.readouterr().err
    assert main(["compare", "--controllers", "passive", "--duration", "-1"]) == 2
    assert "duration" in capsys.readouterr().err


def test_compare_reports_the_time_off_the_ground_by_default(result):
    assert result.table.metrics[-1] == "tyre_off_ground_time"
    assert set(result.off_ground) == set(result.table.columns)
    for name, resp in result.responses.items():
        assert result.off_ground[name] == mrcontrol.metrics.tyre_off_ground_time(resp)
    assert result.table.metrics[:-1] == [
        "rms:a_p", "rms:a_s", "rms:x_p", "rms:seat_travel", "rms:suspension_travel",
        "rms:tyre_force", "peak:a_p", "peak:suspension_travel"]


def test_tune_weighs_and_constrains_registry_metrics():
    result = tune(skyhook(500.0), {"c_sky": (500.0, 8000.0), "plant_c_s": (500.0, 2000.0)},
                  SHORT_STEP, 0.5, weights={"rms:a_p": 1.0, "peak:suspension_travel": 0.5},
                  constrained=["tyre_load_ratio"], maxiter=1, popsize=2, seed=1)
    assert set(result.ratios) == {"rms:a_p", "peak:suspension_travel", "tyre_load_ratio"}
    assert set(result.block_params) == {"controller_c_sky", "plant_c_s"}
    # the ratios are the registry's metrics of the best design over the passive car's
    best = mrcontrol.simulate(closed_loop(skyhook(500.0)), SHORT_STEP, 0.5,
                              params=result.block_params)
    passive = mrcontrol.simulate(closed_loop(None), SHORT_STEP, 0.5)
    for name, ratio in result.ratios.items():
        assert ratio == pytest.approx(mrcontrol.evaluate_metric(best, name)
                                      / mrcontrol.evaluate_metric(passive, name), rel=1e-6)
    with pytest.raises(ValueError, match="weights or constrained: unknown metric "
                                         "'seat_acceleration'; registered metrics"):
        tune(skyhook(), {"c_sky": (500.0, 8000.0)}, SHORT_STEP, 0.5,
             weights={"seat_acceleration": 1.0})
    with pytest.raises(ValueError, match="unknown metric 'travel_rms'"):
        mrcontrol.studies.tuning_objective(passive, {}, constrained=["travel_rms"])


@pytest.mark.slow
@pytest.mark.jax
def test_tune_by_gradient_takes_traceable_registry_names():
    result = tune(skyhook(500.0), {"c_sky": (500.0, 8000.0)}, SHORT_STEP, 0.4,
                  method="gradient", maxiter=2, weights={"rms:a_p": 1.0},
                  constrained=["peak:suspension_travel"])
    assert set(result.ratios) == {"rms:a_p", "peak:suspension_travel"}
    assert result.objective == pytest.approx(
        result.ratios["rms:a_p"]
        + 100.0 * max(result.ratios["peak:suspension_travel"] - 1.0, 0.0) ** 2, rel=1e-12)
    with pytest.raises(ValueError, match="method='gradient' needs metrics JAX can trace "
                                         r"\(rms:<signal>, peak:<signal>\), got \['a_w'\]"):
        tune(skyhook(), {"c_sky": (500.0, 8000.0)}, SHORT_STEP, 0.4, method="gradient",
             weights={"a_w": 1.0}, constrained=[])


def test_compare_takes_registry_names_and_never_hides_a_lift_off():
    bump = mrcontrol.bump(t0=0.05)          # the paper's bump lifts the passive wheel 25 ms
    names = ["rms:a_p", "a_w", "tyre_load_ratio", "tyre_off_ground_time"]
    with pytest.warns(UserWarning, match=r"tyre left the ground for passive \(25\.\d ms\)"):
        res = compare(["passive", "skyhook"], bump, 2.6, metrics=names)
    assert res.table.metrics == names
    for name, resp in res.responses.items():
        for metric in names:
            assert res.table.values[name][metric] == mrcontrol.evaluate_metric(resp, metric)
    assert res.off_ground["passive"] == pytest.approx(0.025, abs=2e-3)
    assert "Wk-weighted RMS" in str(res)
    with pytest.raises(ValueError, match="unknown metric 'a_ww'.*registered metrics.*"
                                         "did you mean 'a_w'"):
        compare(["passive"], bump, 2.6, metrics=["a_ww"])
    with pytest.raises(ValueError, match="unknown metric 'travel_rms'.*rms:<signal>"):
        compare(["passive"], bump, 2.6, metrics="travel_rms")
    with pytest.raises(ValueError, match="'rms:a_q' reads 'a_q'.*outputs are x_p"):
        compare(["passive"], bump, 2.6, metrics=["rms:a_q"])
    with pytest.raises(TypeError, match="metrics must be a registry metric name"):
        compare(["passive"], bump, 2.6, metrics={"seat": ("a_p", "rms", "seat RMS")})


def test_a_zero_baseline_gives_no_percentage():
    table = mrcontrol.studies.comparison._Table(
        {"passive": {"off": 0.0, "a": 2.0}, "x": {"off": 0.1, "a": 1.0},
         "y": {"off": 0.0, "a": 2.0}}, baseline="passive")
    assert table.improvement("y") == {"off": 0.0, "a": 0.0}
    assert np.isnan(table.improvement("x")["off"]) and table.improvement("x")["a"] == -50.0
    assert json.loads(json.dumps(table.to_dict()))["improvement_percent"]["x"]["off"] is None
    assert "nan" in str(table)


def test_compare_on_roads_tabulates_classes_and_speeds():
    with pytest.warns(UserWarning, match="passive .* on class E at 30 m/s"):
        frame = mrcontrol.compare_on_roads(["passive"], ("A", "E"), (10, 30), 2.6)
    assert list(frame.columns) == ["controller", "road", "road_class", "speed", "seed",
                                   "a_w", "vdv", "tyre_load_ratio", "tyre_off_ground_time"]
    assert frame.attrs["units"]["a_w"] == "m/s^2" and set(frame["road"]) == {"ISO A", "ISO E"}
    assert len(frame) == 4 and set(frame["road_class"]) == {"A", "E"}
    a = frame[frame.road_class == "A"].reset_index()
    e = frame[frame.road_class == "E"].reset_index()
    # One seed: class E is class A scaled by 2**4, and the passive car is linear.
    for metric in ("a_w", "vdv", "tyre_load_ratio"):
        assert np.allclose(e[metric] / a[metric], 16.0, rtol=1e-9)
    assert (a["tyre_off_ground_time"] == 0).all() and e["tyre_off_ground_time"].max() > 0
    with pytest.warns(UserWarning, match="car"):      # tyre_force is recorded for the check
        table = mrcontrol.compare_on_roads({"car": None}, "AE", (10, 30), 2.6,
                                           as_frame=False, outputs=["a_p"])
    assert isinstance(table, dict) and np.array_equal(table["a_w"], frame["a_w"].to_numpy())
    assert list(table["controller"]) == ["car"] * 4


def test_compare_on_roads_bad_input():
    with pytest.raises(ValueError, match="road class|class"):
        mrcontrol.compare_on_roads(["passive"], ("Z",), (10,), 2.6)
    with pytest.raises(ValueError, match="speed must be > 0"):
        mrcontrol.compare_on_roads(["passive"], ("A",), (0,), 2.6)
    with pytest.raises(ValueError, match="unknown metric"):
        mrcontrol.compare_on_roads(["passive"], ("A",), (10,), 2.6, metrics=["nope"])
    with pytest.raises(TypeError, match="registry metric name or a sequence"):
        mrcontrol.compare_on_roads(["passive"], metrics={"a": ("a_p", "rms")})
    with pytest.raises(ValueError, match="must not be empty"):
        mrcontrol.compare_on_roads(["passive"], (), (10,), 2.6)


def test_to_pandas_is_tidy_with_the_units_in_attrs(result, tmp_path):
    pd = pytest.importorskip("pandas")
    frame = result.to_pandas()
    assert list(frame.columns) == ["controller", "road", "road_class", "speed", "seed",
                                   *result.table.metrics]
    assert list(frame["controller"]) == result.table.columns
    assert frame.loc[1, "rms:a_p"] == result.table.values["skyhook"]["rms:a_p"]
    assert frame.attrs["metrics"] == result.table.metrics
    assert frame.attrs["units"]["rms:a_p"] == "m/s^2"
    assert frame.attrs["units"]["tyre_off_ground_time"] == "s"
    # a step is neither an ISO road, driven at a speed, nor random: missing data
    assert set(frame["road"]) == {"step"} and frame["road_class"].isna().all()
    assert frame["speed"].isna().all() and frame["seed"].isna().all()
    result.to_csv(tmp_path / "t.csv")
    back = pd.read_csv(tmp_path / "t.csv")
    assert list(back.columns) == list(frame.columns)
    assert np.allclose(back["rms:a_p"], frame["rms:a_p"], rtol=1e-12)


def test_compare_on_a_named_road_matches_compare_on_roads():
    pytest.importorskip("pandas")
    names = ["rms:a_p", "tyre_load_ratio"]
    road = {"kind": "iso8608", "class": "C", "length": 20.0 * 0.3}   # as compare_on_roads
    one = compare(["skyhook"], road, 0.3, speed=20.0, seed=3, engine="numpy", metrics=names)
    grid = mrcontrol.compare_on_roads(["passive", "skyhook"], "C", [20.0], 0.3, seeds=[3],
                                      engine="numpy", metrics=names)
    frame = one.to_pandas()
    assert list(frame.columns) == list(grid.columns)
    assert frame.attrs == grid.attrs
    for column in ("controller", "road", "road_class", "speed", "seed"):
        assert list(frame[column]) == list(grid[column]), column
    assert np.allclose(frame[names], grid[names], rtol=1e-9)


def test_roads_by_short_name():
    from mrcontrol.studies.builders import road_description

    iso_c = {"kind": "iso8608", "class": "C"}
    assert road_description("C") == road_description("iso8608:c") == iso_c
    assert road_description("step") == {"kind": "step"}
    assert road_description(iso_c) == iso_c and road_description(iso_c) is not iso_c
    for bad, words in [("Z", "road kinds are iso8608, step.*ISO 8608 class is one of A, B"),
                       ("step:3", "unknown road 'step:3'"),
                       ("iso8608:Q", "ISO 8608 class must be one of")]:
        with pytest.raises(ValueError, match=words):
            road_description(bad)
    with pytest.raises(TypeError, match="road must be a road name"):
        road_description(3)
    spec = mrcontrol.StudySpec(controllers=["passive"], roads=["C", "iso8608:B", "step"],
                               duration=1.0)
    assert [(r.label, r.kind) for r in spec.roads] == [
        ("ISO C", "iso8608"), ("ISO B", "iso8608"), ("step", "step")]
    with pytest.raises(ValueError, match=r"roads\[0\]: unknown road 'Q1'"):
        mrcontrol.StudySpec(controllers=["passive"], roads=["Q1"], duration=1.0)


def test_compare_refuses_a_duration_before_the_road_and_stray_arguments():
    late = mrcontrol.step(0.1, t0=0.5)
    with pytest.raises(ValueError, match=r"duration 0.2 s ends before the road excites the "
                                         r"car.*\[0, 0.2\] s \(it starts at t = 0.5 s\)"):
        compare(["skyhook"], late, 0.2)
    with pytest.raises(ValueError, match="duration 1 s ends before.*flat"):
        compare(["skyhook"], mrcontrol.step(0.0), 1.0)
    with pytest.raises(ValueError, match="speed: only a road description"):
        compare(["skyhook"], late, 1.0, speed=20.0)
    with pytest.raises(ValueError, match="seed: a 'step' road does not take a seed"):
        compare(["skyhook"], "step", 1.0, seed=2)
    with pytest.raises(ValueError, match="unknown road 'Z'.*iso8608:<class>"):
        compare(["skyhook"], "Z", 1.0)
    with pytest.raises(ValueError, match="speed must be > 0"):
        compare(["skyhook"], "C", 1.0, speed=0.0)


def test_compare_refuses_a_road_that_gives_its_class_twice():
    # 'class' and 'road_class' are one option: neither may be silently dropped
    with pytest.raises(ValueError, match="both 'class' and 'road_class'"):
        mrcontrol.compare(["skyhook"], {"kind": "iso8608", "class": "C", "road_class": "E"},
                          0.5, speed=20.0)

"""Studies: the spec as plain data, in-process and dask runs, resumption, results."""

import argparse
import os
import pickle
import time

import control
import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import mrcontrol
from mrcontrol.studies import read_study, run_study, study
from mrcontrol.studies.result_plots import plot_study_boxes, plot_study_speed
from mrcontrol.studies.results import study_improvement, study_ranking, study_summary
from mrcontrol.studies.run import study_command
from mrcontrol.studies.spec import StudySpec

# Short scenarios on the numpy engine: no compilation, in any process.
FAST = {"duration": 0.1, "step": 1e-3, "dt": 2e-3, "engine": "numpy"}
METRICS = ["rms:a_p", "tyre_load_ratio"]


def small_spec(**changes):
    arguments = {"controllers": ["passive", {"name": "skyhook", "label": "sky"}],
                 "roads": [{"kind": "iso8608", "class": "C", "length": 100.0},
                           {"kind": "paper_bump"}],
                 "speeds": [10.0, 20.0], "seeds": 2, "metrics": METRICS,
                 "params": {"plant_m_s": {"distribution": "uniform", "relative": 0.2},
                            "controller_c_sky": [1500.0, 3000.0]}, **FAST}
    arguments.update(changes)
    return StudySpec(**arguments)


@pytest.fixture(scope="module")
def spec():
    return small_spec()


@pytest.fixture(scope="module")
def table(spec):
    return run_study(spec, chunk_size=4, progress=False)


@pytest.fixture(scope="module")
def cluster_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    client = distributed.Client(cluster)
    client.run(__import__, "mrcontrol.studies.plan")     # workers import while the rest runs
    yield client
    client.close()
    cluster.close()


def test_rows_and_columns(table):
    # passive: ISO (2 speeds x 2 seeds) + bump (2 seeds, m_s drawn) = 6;
    # sky: the same x 2 values of c_sky = 12.
    assert len(table) == 18
    assert list(table.columns) == ["scenario", "controller", "road", "speed",
                                   "controller_c_sky", "plant_m_s", "seed", *METRICS]
    assert table["scenario"].tolist() == list(range(18))
    assert list(table["controller"].cat.categories) == ["passive", "sky"]
    passive = table[table["controller"] == "passive"]
    assert passive["controller_c_sky"].isna().all()
    bump = table[table["road"] == "paper_bump"]
    assert bump["speed"].isna().all() and bump["seed"].notna().all()
    # The same seed draws the same car for every controller; another seed another car.
    by_seed = table.groupby("seed")["plant_m_s"].nunique()
    assert (by_seed == 1).all() and table["plant_m_s"].nunique() == 2
    assert np.all(np.abs(table["plant_m_s"] / mrcontrol.QuarterCarParams().m_s - 1) <= 0.2)
    assert np.isfinite(table[METRICS].to_numpy()).all()


def test_chunk_equals_a_direct_batch(table):
    row = table[(table["controller"] == "sky") & (table["road"] == "ISO C")].iloc[3]
    loop = mrcontrol.closed_loop(mrcontrol.skyhook())
    road = mrcontrol.iso8608_road("C", row["speed"], 100.0, seed=int(row["seed"]))
    response = mrcontrol.simulate_batch(
        loop, [road], FAST["duration"], engine="numpy", dt=FAST["dt"], step=FAST["step"],
        params={"plant_m_s": [row["plant_m_s"]], "controller_c_sky": [row["controller_c_sky"]]})
    assert mrcontrol.rms(response, "a_p")[0] == pytest.approx(row["rms:a_p"], rel=1e-12)


def test_spec_round_trips_through_toml_and_pickle(tmp_path):
    spec = small_spec(damper="paper", roads=[
        {"kind": "iso8608", "class": "b", "length": 50.0, "label": "smooth"},
        {"kind": "measured", "distance": [0.0, 1.0, 2.0, 3.0], "height": [0.0, 0.01, 0.0, 0.0]},
        {"kind": "bump", "height": 0.05}])
    assert StudySpec.from_toml(spec.to_toml()) == spec
    path = tmp_path / "study.toml"
    path.write_text(spec.to_toml())
    assert StudySpec.from_toml(path) == spec
    assert StudySpec.from_toml(str(path)) == spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    assert pickle.loads(pickle.dumps(spec)).digest() == spec.digest()
    assert spec.roads[0].label == "smooth" and spec.roads[0].options.to_dict()["class"] == "B"


def test_measured_profile_from_a_file(tmp_path):
    np.savetxt(tmp_path / "profile.csv", [[0.0, 0.0], [5.0, 0.02], [10.0, 0.0]], delimiter=",")
    (tmp_path / "s.toml").write_text(
        'controllers = {passive = {}}\nmetrics = ["rms:a_p"]\n'
        '[[roads]]\nkind = "measured"\nfile = "profile.csv"\n')
    spec = StudySpec.from_toml(tmp_path / "s.toml")
    assert spec.roads[0].options.to_dict()["height"] == [0.0, 0.02, 0.0]


@pytest.mark.parametrize("changes, words", [
    ({"controllers": ["skyhok"]}, ["unknown controller 'skyhok'", "skyhook"]),
    ({"controllers": [{"name": "skyhook", "c_sky": -1.0}]}, ["c_sky"]),
    ({"roads": [{"kind": "iso"}]}, ["roads[0]['kind']", "'iso8608'"]),
    ({"roads": [{"kind": "iso8608", "class": "Z"}]}, ["class", "'H'"]),
    ({"roads": [{"kind": "iso8608"}]}, ["needs 'class'"]),
    ({"roads": [{"kind": "paper_step", "height": 1.0}]}, ["unknown option", "none"]),
    ({"metrics": ["rms:a_q"]}, ["a_q"]),
    ({"metrics": ["vdv2"]}, ["unknown metric 'vdv2'", "tyre_load_ratio"]),
    ({"params": {"plant_ms": [1.0]}}, ["unknown parameter 'plant_ms'", "plant_m_s"]),
    ({"params": {"plant_m_s": []}}, ["params['plant_m_s'] has no values"]),
    ({"params": {"plant_m_s": {"distribution": "beta"}}}, ["'uniform'", "'normal'"]),
    ({"params": {"plant_m_s": {"distribution": "uniform", "mean": 1.0}}}, ["low, high"]),
    ({"speeds": []}, ["speeds has no values"]),
    ({"seeds": []}, ["seeds has no values"]),
    ({"controllers": []}, ["controllers has no values", "CONTROLLERS"]),
    ({"metrics": []}, ["metrics has no values"]),
    ({"controllers": ["passive", "passive"]}, ["appears twice"]),
    ({"engine": "fortran"}, ["engine", "'jax'"]),
])
def test_bad_input_names_the_factor_and_the_accepted_values(changes, words):
    with pytest.raises(ValueError) as error:
        small_spec(**changes)
    for word in words:
        assert word in str(error.value)


def test_bad_toml_and_unknown_keys():
    with pytest.raises(ValueError, match="not valid TOML"):
        StudySpec.from_toml("controllers = [\n")
    with pytest.raises(ValueError, match="unknown study key.*'speed'"):
        StudySpec.from_toml('controllers = ["passive"]\nroads = ["paper_step"]\nspeed = 3\n')


# A local cluster takes seconds to start and its worker processes import the
# package anew: the two cluster tests run with the slow ones (pytest -m slow).
@pytest.mark.slow
def test_in_process_and_local_cluster_identical(spec, table, cluster_client):
    distributed_table = run_study(spec, client=cluster_client, chunk_size=4, progress=False)
    pd.testing.assert_frame_equal(distributed_table, table)


@pytest.mark.slow
def test_killed_worker_loses_nothing(spec, table, cluster_client):
    killed = []

    def kill_a_busy_worker(chunk, rows):
        if killed:
            return
        busy = [w for w, keys in cluster_client.processing().items() if keys]
        if busy:
            cluster_client.run(_exit_process, workers=busy[:1], wait=False)
            killed.append(busy[0])

    again = run_study(spec, client=cluster_client, chunk_size=4, progress=False,
                      on_chunk=kill_a_busy_worker)
    assert killed
    pd.testing.assert_frame_equal(again, table)


async def _exit_process():
    os._exit(1)


class Interrupt(Exception):
    pass


@pytest.mark.slow
def test_interrupted_study_resumes_from_its_output(spec, table, tmp_path):
    output = tmp_path / "results.parquet"
    seen = []

    def fail_after_two(chunk, rows):
        seen.append(chunk)
        if len(seen) == 2:
            raise Interrupt

    def record(chunk, rows):
        seen.append(chunk)
        # each chunk's rows, as the study's table holds them
        expected = table[table["scenario"].isin(rows["scenario"])].reset_index(drop=True)
        pd.testing.assert_frame_equal(rows.reset_index(drop=True), expected,
                                      check_categorical=False)

    with pytest.raises(Interrupt):
        run_study(spec, chunk_size=4, output=output, progress=False, on_chunk=fail_after_two)
    assert len(list(output.glob("part-*.parquet"))) == 2
    assert len(read_study(output)) == 6         # passive on ISO C (4) and on the bump (2)
    seen.clear()
    resumed = run_study(spec, chunk_size=4, output=output, progress=False, on_chunk=record)
    assert seen == [2, 3, 4]                   # only the chunks that were missing ran
    pd.testing.assert_frame_equal(resumed, table)
    pd.testing.assert_frame_equal(read_study(output), table)
    assert len(pd.read_parquet(output)) == len(table)
    # An output of another study is refused, with how to resume or overwrite.
    other = small_spec(seeds=[5, 6])
    with pytest.raises(ValueError, match="another study.*resume.*overwrite=True"):
        run_study(other, chunk_size=4, output=output, progress=False)
    with pytest.raises(ValueError, match="another study"):
        run_study(spec, chunk_size=3, output=output, progress=False)
    seen.clear()
    replaced = run_study(other, chunk_size=8, output=output, overwrite=True, progress=False,
                         on_chunk=lambda chunk, rows: seen.append(chunk))
    assert len(replaced) == 18 and set(replaced["seed"]) == {5, 6} and seen == [0, 1, 2, 3]
    with pytest.raises(TypeError, match="on_chunk must be a callable"):
        run_study(spec, on_chunk="print")


def test_scheduler_that_does_not_answer_fails_fast():
    start = time.perf_counter()
    with pytest.raises(ConnectionError, match="no dask scheduler answers"):
        run_study(small_spec(), client="tcp://127.0.0.1:9", connect_timeout=1.0)
    assert time.perf_counter() - start < 15.0


def test_results_helpers(table):
    # Grouped by every factor the study varies: 9 groups of the 2 seeds each
    # (passive: ISO C x 2 speeds + bump; sky: the same x 2 values of c_sky).
    summary = study_summary(table)
    assert summary.shape == (9, 2 * 6)
    assert summary.index.names == ["controller", "road", "speed", "controller_c_sky"]
    assert (summary[("rms:a_p", "n")] == 2).all()
    assert summary.loc[("passive", "ISO C", 20.0), ("rms:a_p", "mean")].item() == \
        pytest.approx(table[(table["controller"] == "passive") & (table["speed"] == 20.0)]
                      ["rms:a_p"].mean())
    assert study_summary(table, by="controller")[("rms:a_p", "n")].tolist() == [6, 12]
    ranking = study_ranking(table, "tyre_load_ratio")      # per road and speed
    assert ranking.columns.names == ["road", "speed"] and ranking.shape == (2, 4)
    assert set(ranking[("ISO C", 10.0)]) == {1.0, 2.0}
    assert sorted(study_ranking(table, "rms:a_p", by="road").columns) == \
        ["ISO C", "mean_rank", "paper_bump"]
    change = study_improvement(table)
    assert list(change.index.get_level_values("controller").unique()) == ["sky"]
    assert change.index.names == ["controller", "road", "speed", "controller_c_sky"]
    # Paired by hand: skyhook against the passive car on the same road, speed and car.
    sky = table[(table["controller"] == "sky") & (table["road"] == "ISO C")
                & (table["speed"] == 10.0) & (table["controller_c_sky"] == 1500.0)]
    base = table[(table["controller"] == "passive") & (table["road"] == "ISO C")]
    merged = sky.merge(base, on=["road", "speed", "plant_m_s", "seed"])
    expected = (100 * (merged["rms:a_p_x"] - merged["rms:a_p_y"]) / merged["rms:a_p_y"]).mean()
    assert len(merged) == 2
    assert change.loc[("sky", "ISO C", 10.0, 1500.0), "rms:a_p"] == pytest.approx(expected)
    with pytest.raises(ValueError, match="baseline 'fuzzy'"):
        study_improvement(table, baseline="fuzzy")
    with pytest.raises(ValueError, match="no metric column"):
        study_summary(table, metrics=["vdv:a_p"])


def test_box_plots_facet_by_every_factor(table):
    boxes = plot_study_boxes(table, "rms:a_p")
    assert isinstance(boxes, control.ControlPlot) and boxes.axes.shape == (1, 1)
    ax = boxes.axes[0, 0]
    # One group per road and speed; one box per controller and value of its gain.
    assert [t.get_text() for t in ax.get_xticklabels()] == \
        ["ISO C\n10 m/s", "ISO C\n20 m/s", "paper_bump"]
    assert len(boxes.lines[0, 0]) == 9
    labels = ["passive", "sky (controller_c_sky=1500)", "sky (controller_c_sky=3000)"]
    assert [t.get_text() for t in boxes.legend.get_texts()] == labels
    # Each controller in its own fixed colour, its gains in hatches.
    assert [mcolors.to_hex(b.get_facecolor()) for b in boxes.lines[0, 0]] == \
        [mrcontrol.analysis.controller_color(c) for c in ["passive"] * 3 + ["sky"] * 6]
    assert [b.get_hatch() or "" for b in boxes.lines[0, 0][3:]] == [""] * 3 + ["//"] * 3
    # The median of the first box is that of passive on ISO C at 10 m/s.
    rows = table[(table["controller"] == "passive") & (table["speed"] == 10.0)]
    median = ax.get_lines()[4].get_ydata()[0]      # whiskers, caps, then the median
    assert median == pytest.approx(rows["rms:a_p"].median())
    facets = plot_study_boxes(table, "rms:a_p", facet="speed")
    assert facets.axes.shape == (1, 3)
    assert [a.get_title() for a in facets.axes[0]] == ["10 m/s", "20 m/s", "no speed"]
    assert [len(drawn) for drawn in facets.lines[0]] == [3, 3, 3]
    with pytest.raises(ValueError, match="3 panels"):
        plot_study_boxes(table, "rms:a_p", facet="speed", ax=plt.subplots()[1])
    plt.close("all")


def test_speed_plot_labels_its_bands(table):
    speed = plot_study_speed(table, "tyre_load_ratio", ax=plt.subplots()[1])
    assert isinstance(speed, control.ControlPlot)
    assert len(speed.lines[0, 0]) == 3             # passive, sky x 2 gains (one road)
    assert [mcolors.to_hex(line.get_color()) for line in speed.lines[0, 0]] == \
        [mrcontrol.analysis.controller_color(c) for c in ("passive", "sky", "sky")]
    texts = [t.get_text() for t in speed.legend.get_texts()]
    assert texts[3:] == [f"{label}: p5-p95" for label in texts[:3]]
    bands = speed.axes[0, 0].collections
    assert len(bands) == 3 and all(0 < b.get_alpha() < 0.5 for b in bands)
    assert speed.figure is speed.axes[0, 0].figure
    plt.close("all")


def test_summary_of_a_two_speed_study_has_a_speed_column():
    spec = StudySpec(["passive"], [{"kind": "iso8608", "class": "C", "length": 50.0}],
                     speeds=[10.0, 20.0], seeds=3, metrics=["rms:a_p"], **FAST)
    summary = study_summary(run_study(spec, progress=False))
    assert summary.index.names == ["controller", "road", "speed"]
    assert summary.index.get_level_values("speed").tolist() == [10.0, 20.0]
    assert summary[("rms:a_p", "n")].tolist() == [3, 3]


def test_study_function_and_to_pandas():
    result = study("passive", {"kind": "paper_step"}, metrics=["peak:a_p"], progress=False,
                   **FAST)
    assert len(result) == 1 and result["seed"].isna().all() and result["speed"].isna().all()
    frame = mrcontrol.simulate(mrcontrol.closed_loop(None), mrcontrol.paper_step(), 0.01,
                               engine="numpy").to_pandas()
    assert {"time", "a_p"} <= set(frame.columns)


def test_cli_command(tmp_path, capsys):
    spec = small_spec(controllers=["passive", "skyhook"], params={}, seeds=1, speeds=[10.0])
    path = tmp_path / "study.toml"
    path.write_text(spec.to_toml())
    args = argparse.Namespace(spec=str(path), scheduler=None, output=str(tmp_path / "out"),
                              overwrite=False, chunk_size=8)
    assert study_command(args) == 0
    out = capsys.readouterr().out
    assert "4 scenarios" in out and "change against passive" in out
    args.spec = str(tmp_path / "missing.toml")
    assert study_command(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("mrcontrol study: ") and err.count("\n") == 1


def test_a_registered_road_kind_is_known_to_study_descriptions():
    from mrcontrol.studies import builders

    with pytest.raises(ValueError, match="unknown|'kind'"):
        StudySpec(["passive"], [{"kind": "my_step"}], duration=1.0)
    kind = mrcontrol.studies.RoadKind(lambda speed, seed, height=0.05: mrcontrol.step(height),
                                      False, False, (), ("height",))
    mrcontrol.studies.register_road_kind("my_step", kind)
    try:
        _check_registered_kind(builders, kind)
    finally:
        del builders.ROAD_KINDS["my_step"]


def _check_registered_kind(builders, kind):
    spec = StudySpec(["passive"], [{"kind": "my_step", "height": 0.02}], duration=1.0)
    assert spec.roads[0].kind == "my_step"
    road = builders.build_road(spec.roads[0], 10.0, 0)
    assert road(1.0) == pytest.approx(0.02)
    with pytest.raises(ValueError, match="road kind 'my_step' is already registered"):
        mrcontrol.studies.register_road_kind("my_step", kind)
    with pytest.raises(ValueError, match="must be an identifier"):
        mrcontrol.studies.register_road_kind("my step", kind)
    with pytest.raises(TypeError, match="kind must be a RoadKind"):
        mrcontrol.studies.register_road_kind("other", lambda speed, seed: None)


def test_chunks_of_equal_cost_and_resume_reports_reused_chunks(tmp_path, capsys):
    from mrcontrol.studies.plan import TARGET_CHUNKS, chunk_costs, study_chunks

    spec = StudySpec(["passive", "constant_0A", "fuzzy"],
                     [{"kind": "iso8608", "class": c, "length": 50.0} for c in "ABCD"],
                     speeds=[10.0, 20.0, 30.0], seeds=56, metrics=["rms:a_p"], **FAST)
    chunks = study_chunks(spec, 256)
    costs = chunk_costs(spec, chunks)
    # Every scenario once, in order; chunks of about one TARGET_CHUNKS-th of the cost,
    # so an expensive controller's chunks hold fewer scenarios.
    assert [s for _, a, b, _ in chunks for s in range(a, b)] == \
        [s for g in mrcontrol.studies.plan.study_plan(spec) for s in range(g.size)]
    assert len(chunks) >= TARGET_CHUNKS and costs.max() <= 1.25 * costs.min()
    sizes = {spec.controllers[mrcontrol.studies.plan.study_plan(spec)[g].controller].name:
             b - a for g, a, b, _ in chunks}
    assert sizes["passive"] > sizes["constant_0A"] > sizes["fuzzy"]
    assert max(b - a for _, a, b, _ in study_chunks(spec, 16)) == 16   # chunk_size caps
    # A resumed study says how many chunks it reused.
    small = small_spec(controllers=["passive"], params={}, seeds=1)
    path = tmp_path / "study.toml"
    path.write_text(small.to_toml())
    args = argparse.Namespace(spec=str(path), scheduler=None, output=str(tmp_path / "out"),
                              overwrite=False, chunk_size=1)
    assert study_command(args) == 0
    assert "resumed" not in capsys.readouterr().out
    (tmp_path / "out" / "part-000001.parquet").unlink()
    assert study_command(args) == 0
    assert "resumed: 2 of 3 chunks reused from " + str(tmp_path / "out") in \
        capsys.readouterr().out
    table = read_study(tmp_path / "out")
    again = run_study(small, chunk_size=1, output=tmp_path / "out", progress=False)
    assert again.attrs["reused_chunks"] == again.attrs["chunks"] == 3
    pd.testing.assert_frame_equal(again, table)

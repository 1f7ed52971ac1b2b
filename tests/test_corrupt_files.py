"""Every file the toolbox reads, corrupted: a clear ValueError naming the file, never a crash.

Readers: a study's output (its manifest and Parquet parts, :func:`read_study`
and :func:`study` resuming), study TOML files (:meth:`StudySpec.from_toml`),
measured road profiles in CSV (``file =`` of a measured road) and MATLAB
``.fis`` files (:func:`read_fis`). Each is fed truncated data, data of the
wrong JSON type, missing keys, wrong columns, non-numeric cells, NaN,
non-monotonic distances, empty files, binary garbage and another encoding.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrcontrol.fuzzy.fis import read_fis
from mrcontrol.studies import read_study, study
from mrcontrol.studies.spec import MAX_SCENARIOS, StudySpec
from mrcontrol.studies.store import MANIFEST
from mrcontrol.studies.toml_files import read_profile

FAST = {"duration": 0.1, "step": 1e-3, "dt": 2e-3, "engine": "numpy", "metrics": ["rms:a_p"]}
SPEC = StudySpec(["passive", "skyhook"], [{"kind": "paper_bump"}], **FAST)
GARBAGE = bytes(range(256)) * 4
PART0 = "part-000000.parquet"


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished study's output (two chunks), run once."""
    output = tmp_path_factory.mktemp("study") / "results.parquet"
    table = study(SPEC, output=output, progress=False)
    assert sorted(p.name for p in output.iterdir()) == [MANIFEST, PART0, "part-000001.parquet"]
    return output, table


@pytest.fixture
def output(finished, tmp_path):
    """A fresh copy of the finished output, to corrupt."""
    copy = tmp_path / "results.parquet"
    shutil.copytree(finished[0], copy)
    return copy


def test_the_intact_output_reads_back(finished):
    output, table = finished
    pd.testing.assert_frame_equal(read_study(output), table)


# -- the manifest ---------------------------------------------------------------------------
def _manifest(output):
    return json.loads((output / MANIFEST).read_text())


MANIFESTS = {
    "a JSON list": lambda m: json.dumps([m]).encode(),
    "a JSON string": lambda m: b'"mrcontrol-study/1"',
    "a JSON number": lambda m: b"5",
    "JSON null": lambda m: b"null",
    "truncated": lambda m: json.dumps(m).encode()[:40],
    "empty": lambda m: b"",
    "binary garbage": lambda m: GARBAGE,
    "UTF-16": lambda m: json.dumps(m).encode("utf-16"),
    "no spec": lambda m: json.dumps({k: v for k, v in m.items() if k != "spec"}).encode(),
    "no format": lambda m: json.dumps({k: v for k, v in m.items() if k != "format"}).encode(),
    "no chunks": lambda m: json.dumps({k: v for k, v in m.items() if k != "chunks"}).encode(),
    "a spec list": lambda m: json.dumps({**m, "spec": [1, 2]}).encode(),
    "a spec of another kind": lambda m: json.dumps({**m, "spec": {"bogus": 1}}).encode(),
    "an invalid spec": lambda m: json.dumps(
        {**m, "spec": {**m["spec"], "controllers": {"x": {"name": "no_such"}}}}).encode(),
    "chunk_size a bool": lambda m: json.dumps({**m, "chunk_size": True}).encode(),
    "chunks negative": lambda m: json.dumps({**m, "chunks": -1}).encode(),
    "digest a number": lambda m: json.dumps({**m, "digest": 3}).encode(),
    "nested too deeply": lambda m: b"[" * 100_000 + b"]" * 100_000,
}


@pytest.mark.parametrize("damage", list(MANIFESTS))
def test_a_damaged_manifest_is_a_value_error_naming_it(output, damage):
    (output / MANIFEST).write_bytes(MANIFESTS[damage](_manifest(output)))
    with pytest.raises(ValueError, match=str(output).replace("\\", "\\\\")):
        read_study(output)


@pytest.mark.parametrize("damage", ["a JSON list", "a JSON number", "binary garbage",
                                    "no format"])
def test_a_study_resuming_a_damaged_output_refuses_it(output, damage):
    (output / MANIFEST).write_bytes(MANIFESTS[damage](_manifest(output)))
    with pytest.raises(ValueError, match="not a study's output|another study"):
        study(SPEC, output=output, progress=False)


def test_a_study_resuming_its_output_without_a_spec_rewrites_the_manifest(output, finished):
    (output / MANIFEST).write_bytes(MANIFESTS["no spec"](_manifest(output)))
    table = study(SPEC, output=output, progress=False)
    assert table.attrs["reused_chunks"] == 2
    assert _manifest(output)["spec"] == SPEC.to_dict()


def test_an_output_without_a_manifest_is_not_a_study(output):
    (output / MANIFEST).unlink()
    with pytest.raises(ValueError, match="is not the output of a study"):
        read_study(output)


# -- the Parquet parts ----------------------------------------------------------------------
def _rewrite(output, change):
    table = pd.read_parquet(output / PART0)
    change(table).to_parquet(output / PART0, index=False)


def _set(column, value):
    def change(table):
        table[column] = value
        return table
    return change


PARTS = {
    "truncated": lambda o: (o / PART0).write_bytes((o / PART0).read_bytes()[:100]),
    "empty": lambda o: (o / PART0).write_bytes(b""),
    "binary garbage": lambda o: (o / PART0).write_bytes(GARBAGE),
    "another table": lambda o: pd.DataFrame({"a": [1.0], "b": ["x"]}).to_parquet(o / PART0),
    "a metric missing": lambda o: _rewrite(o, lambda t: t.drop(columns="rms:a_p")),
    "an extra column": lambda o: _rewrite(o, _set("extra", 1.0)),
    "non-numeric metric": lambda o: _rewrite(o, _set("rms:a_p", "high")),
    "an infinite metric": lambda o: _rewrite(o, _set("rms:a_p", np.inf)),
    "boolean speed": lambda o: _rewrite(o, _set("speed", True)),
    "a speed not the study's": lambda o: _rewrite(o, _set("speed", 7.0)),
    "an unknown controller": lambda o: _rewrite(o, _set("controller", "ghost")),
    "an unknown road": lambda o: _rewrite(o, _set("road", "ghost")),
    "a NaN scenario": lambda o: _rewrite(o, _set("scenario", np.nan)),
    "a fractional scenario": lambda o: _rewrite(o, _set("scenario", 0.5)),
    "a scenario past the study": lambda o: _rewrite(o, _set("scenario", 99)),
    "a seed below -1": lambda o: _rewrite(o, _set("seed", -5)),
    "a scenario twice": lambda o: _rewrite(o, _set("scenario", 1)),
}


@pytest.mark.parametrize("damage", list(PARTS))
def test_a_damaged_part_is_a_value_error_naming_it(output, damage):
    PARTS[damage](output)
    with pytest.raises(ValueError, match="results.parquet") as error:
        read_study(output)
    if damage != "a scenario twice":
        assert PART0 in str(error.value)


def test_a_part_past_the_manifests_chunks_is_not_read(output, finished):
    shutil.copy(output / PART0, output / "part-000007.parquet")
    pd.testing.assert_frame_equal(read_study(output), finished[1])


def test_a_metric_that_is_nan_is_kept(output):
    _rewrite(output, _set("rms:a_p", np.nan))
    assert read_study(output)["rms:a_p"].isna().sum() == 1


# -- study TOML files and their measured profiles -------------------------------------------
BASE = 'controllers = ["skyhook"]\nduration = 1.0\n'


def _measured(file, extra=""):
    return BASE + f'[[roads]]\nkind = "measured"\nfile = "{file}"\n{extra}'


@pytest.mark.parametrize("source", [5, None, b"controllers = 1", ["a.toml"], 2.5])
def test_from_toml_refuses_what_is_neither_text_nor_a_path(source):
    with pytest.raises(TypeError, match="source must be a path"):
        StudySpec.from_toml(source)


TOMLS = {
    "truncated": (BASE + '[[roads]]\nkind = "paper_bu').encode(),
    "binary garbage": GARBAGE,
    "UTF-16": (BASE + '[[roads]]\nkind = "paper_bump"\n').encode("utf-16"),
    "NUL bytes": BASE.encode() + b"\x00\x00",
    "an unknown key": (BASE + 'speeed = [10.0]\n[[roads]]\nkind = "paper_bump"\n').encode(),
    "an unknown road option": (BASE + '[[roads]]\nkind = "step"\nheigth = 0.1\n').encode(),
    "roads a number": (BASE + "roads = 3\n").encode(),
    "nested too deeply": (BASE + "x = " + "[" * 5000 + "]" * 5000 + "\n").encode(),
    "empty": b"",
}


@pytest.mark.parametrize("damage", list(TOMLS))
def test_a_damaged_study_file_is_a_value_error_naming_it(tmp_path, damage):
    path = tmp_path / "study.toml"
    path.write_bytes(TOMLS[damage])
    with pytest.raises((ValueError, TypeError), match="study.toml") as error:
        StudySpec.from_toml(path)
    assert error.type is ValueError or damage == "roads a number"


@pytest.mark.parametrize("data", [5, None, [("controllers", "passive")], "controllers"])
def test_from_dict_refuses_what_is_not_a_dict(data):
    with pytest.raises(TypeError, match="data must be a dict"):
        StudySpec.from_dict(data)


def test_a_missing_study_file_is_an_os_error(tmp_path):
    with pytest.raises(OSError):
        StudySpec.from_toml(tmp_path / "none.toml")


def test_a_measured_profile_file_reads_relative_to_the_study(tmp_path):
    (tmp_path / "profile.csv").write_text("# distance, height (m)\n0,0\n\n1.5,0.01\n2,0\n")
    (tmp_path / "study.toml").write_text(_measured("profile.csv"))
    road = StudySpec.from_toml(tmp_path / "study.toml").roads[0].options.to_dict()
    assert road == {"distance": [0.0, 1.5, 2.0], "height": [0.0, 0.01, 0.0]}


PROFILES = {
    "one column": (b"0\n1\n2\n", "2 comma-separated columns"),
    "three columns": (b"0,0,0\n1,0,0\n", "2 comma-separated columns"),
    "empty": (b"", "0 sample"),
    "only comments": (b"# nothing\n\n", "0 sample"),
    "one sample": (b"0,0\n", "1 sample"),
    "a header": (b"distance,height\n0,0\n1,0\n", "line 1: the cells must be numbers"),
    "non-numeric cell": (b"0,0\n1,abc\n", "line 2: the cells must be numbers"),
    "NaN": (b"0,0\n1,nan\n", "line 2: values must be finite"),
    "infinite": (b"0,0\ninf,0\n", "line 2: values must be finite"),
    "non-monotonic distance": (b"0,0\n2,0\n1,0\n", "line 3: the distance must increase"),
    "repeated distance": (b"0,0\n1,0\n1,0.1\n", "line 3: the distance must increase"),
    "binary garbage": (GARBAGE, "not UTF-8"),
    "UTF-16": ("0,0\n1,0\n".encode("utf-16"), "not UTF-8"),
    "NUL bytes": (b"0,0\n1,0\x00\n", "NUL"),
    "truncated": (b"0,0\n1,", "line 2: the cells must be numbers"),
}


@pytest.mark.parametrize("damage", list(PROFILES))
def test_a_damaged_profile_is_a_value_error_naming_file_and_line(tmp_path, damage):
    data, message = PROFILES[damage]
    (tmp_path / "profile.csv").write_bytes(data)
    (tmp_path / "study.toml").write_text(_measured("profile.csv"))
    with pytest.raises(ValueError, match="profile.csv") as error:
        StudySpec.from_toml(tmp_path / "study.toml")
    assert message in str(error.value)
    assert "study.toml" in str(error.value)


def test_a_missing_profile_is_an_os_error(tmp_path):
    (tmp_path / "study.toml").write_text(_measured("none.csv"))
    with pytest.raises(OSError):
        StudySpec.from_toml(tmp_path / "study.toml")


CONFLICTS = {
    "file and arrays": (_measured("p.csv", "distance = [0.0, 1.0]\nheight = [0.0, 0.0]\n"),
                        "both 'file' and 'distance' and 'height'"),
    "file and distance": (_measured("p.csv", "distance = [0.0, 1.0]\n"), "both 'file'"),
    "file of another kind": (BASE + '[[roads]]\nkind = "step"\nfile = "p.csv"\n',
                             "'measured' road only"),
    "class twice": (BASE + '[[roads]]\nkind = "iso8608"\nclass = "C"\nroad_class = "D"\n',
                    "both 'class' and 'road_class'"),
    "two labels": ('duration = 1.0\n[controllers.a]\nname = "skyhook"\nlabel = "b"\n'
                   '[[roads]]\nkind = "step"\n', "also gives label 'b'"),
}


@pytest.mark.parametrize("case", list(CONFLICTS))
def test_conflicting_keys_are_errors(tmp_path, case):
    text, message = CONFLICTS[case]
    (tmp_path / "p.csv").write_text("0,0\n1,0\n")
    (tmp_path / "study.toml").write_text(text)
    with pytest.raises(ValueError, match="study.toml") as error:
        StudySpec.from_toml(tmp_path / "study.toml")
    assert message in str(error.value)


def test_a_file_that_is_not_a_string_is_a_type_error(tmp_path):
    (tmp_path / "study.toml").write_text(BASE + '[[roads]]\nkind = "measured"\nfile = 3\n')
    with pytest.raises(TypeError, match="must be a path"):
        StudySpec.from_toml(tmp_path / "study.toml")


@given(st.binary(max_size=200) | st.text(alphabet="0123456789,.-+eE#na \n\t", max_size=80))
@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_any_profile_reads_or_is_a_value_error(tmp_path, data):
    path = tmp_path / "profile.csv"
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    try:
        distance, height = read_profile(path)
    except ValueError as error:
        assert "profile.csv" in str(error)
        return
    assert distance.size == height.size >= 2
    assert np.isfinite(distance).all() and np.isfinite(height).all()
    assert (np.diff(distance) > 0).all()


JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
                    | st.text(max_size=5),
                    lambda inner: st.lists(inner, max_size=3)
                    | st.dictionaries(st.sampled_from(["format", "digest", "chunk_size",
                                                       "chunks", "spec", "x"]), inner,
                                      max_size=5), max_leaves=8)


@given(JSON)
@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_any_json_manifest_is_a_value_error(output, value):
    if isinstance(value, dict) and "format" in value:
        value["format"] = "mrcontrol-study/1"
    (output / MANIFEST).write_text(json.dumps(value))
    with pytest.raises(ValueError, match=MANIFEST + "|not the output"):
        read_study(output)


# -- the number of scenarios ---------------------------------------------------------------
@pytest.mark.parametrize("seeds", [10**12, range(10**12), iter(range(10**12))],
                         ids=["count", "range", "iterator"])
def test_too_many_seeds_are_refused_before_they_are_listed(seeds, monkeypatch):
    # A lower limit keeps the iterator's test fast: it lists at most the limit + 1 seeds.
    monkeypatch.setattr("mrcontrol.studies.spec.MAX_SCENARIOS", 1000)
    with pytest.raises(ValueError, match="limit of 1000 "):
        StudySpec(["skyhook"], ["step"], seeds=seeds)


def test_the_scenario_limit_is_ten_million():
    assert MAX_SCENARIOS == 10**7


def test_too_many_scenarios_are_refused_with_their_count(monkeypatch):
    monkeypatch.setattr("mrcontrol.studies.spec.MAX_SCENARIOS", 1000)
    roads = [{"kind": "iso8608", "class": "C"}]
    StudySpec(["skyhook", "passive"], roads, speeds=[10.0, 20.0], seeds=250)   # 1000: taken
    with pytest.raises(ValueError, match="would give 1004 scenarios, more than the limit"):
        StudySpec(["skyhook", "passive"], roads, speeds=[10.0, 20.0], seeds=251)


# -- .fis files ----------------------------------------------------------------------------
def _fis_text():
    from mrcontrol.controllers.paper_fuzzy import paper_fuzzy_system
    from mrcontrol.fuzzy.fis import format_fis

    return format_fis(paper_fuzzy_system())


FIS = {
    "truncated": lambda text: text[: len(text) // 2].encode(),
    "empty": lambda text: b"",
    "binary garbage": lambda text: GARBAGE,
    "UTF-16": lambda text: text.encode("utf-16"),
    "non-numeric range": lambda text: text.replace("Range=[", "Range=[x", 1).encode(),
    "NaN breakpoint": lambda text: text.replace(":'trimf',[", ":'trimf',[nan ", 1).encode(),
}


@pytest.mark.parametrize("damage", list(FIS))
def test_a_damaged_fis_file_is_a_value_error_naming_it(tmp_path, damage):
    path = tmp_path / "paper.fis"
    path.write_bytes(FIS[damage](_fis_text()))
    with pytest.raises(ValueError, match="paper.fis"):
        read_fis(path)


def test_the_intact_fis_file_reads(tmp_path):
    path = tmp_path / "paper.fis"
    path.write_text(_fis_text())
    assert read_fis(Path(path)) is not None


def test_a_study_of_a_trillion_seeds_is_refused_at_once():
    with pytest.raises(ValueError, match="would give 1000000000000 scenarios"):
        study(["passive"], [{"kind": "iso8608", "class": "C"}], seeds=10**12, progress=False)

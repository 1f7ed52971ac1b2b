"""The virtual test rig, test-data files, the tanh model and fit_damper."""

import dataclasses

import numpy as np
import pytest

from mrcontrol.damper import (
    TANH_SPENCER_FIT,
    ChoiPolynomialDamper,
    SpencerBoucWen,
    TanhDamper,
    fit_damper,
    read_test_data,
)
from mrcontrol.damper import test_rig as rig

pytest.importorskip("jax")
pd = pytest.importorskip("pandas")

TRUE = TANH_SPENCER_FIT
TRUE = dataclasses.replace(TANH_SPENCER_FIT, delta=0.3)
OFF = dataclasses.replace(TRUE, c0=2000.0, alpha1=300.0, beta=30.0, delta=0.2)


def _rig(model=None, noise=0.0, amplitudes=(0.005, 0.01), currents=(0.0, 2.0), **kw):
    return rig(TanhDamper(TRUE) if model is None else model, amplitudes=list(amplitudes),
                    frequencies=[2.0], currents=list(currents), cycles=2, sample_rate=200.0,
                    noise=noise, seed=3, **kw)


@pytest.fixture(scope="module")
def clean():
    return _rig()


# -- the rig ---------------------------------------------------------------------
def test_the_rig_returns_tidy_si_time_series(clean):
    assert list(clean.columns) == ["test", "waveform", "amplitude", "frequency", "time",
                                   "displacement", "velocity", "current", "force"]
    assert clean["test"].nunique() == 4
    one = clean[clean["test"] == 3]
    # a sine after its ramp-in period: peak = amplitude, velocity = d(displacement)/dt
    assert one["displacement"].abs().max() == pytest.approx(0.01, rel=1e-3)
    dxdt = np.gradient(one["displacement"].to_numpy(), one["time"].to_numpy())
    assert np.max(np.abs(dxdt - one["velocity"]))[()] < 0.02 * one["velocity"].abs().max()
    assert set(one["current"]) == {2.0}


@pytest.mark.parametrize("waveform", ["triangle", "random"])
def test_other_waveforms_start_from_rest_at_zero(waveform):
    data = _rig(waveform=waveform, amplitudes=[0.01], currents=[1.0])
    assert data["displacement"].iloc[0] == pytest.approx(0.0, abs=1e-12)
    assert data["displacement"].abs().max() == pytest.approx(0.01, rel=2e-2)
    if waveform == "triangle":       # constant-velocity strokes of 4 a f
        assert set(np.round(np.abs(data["velocity"]), 9)) <= {0.0, 0.08}


def test_rig_noise_is_relative_and_seeded(clean):
    noisy = _rig(noise=0.01)
    again = _rig(noise=0.01)
    assert np.array_equal(noisy["force"], again["force"])
    for _, g in noisy.groupby("test"):
        ref = clean.loc[g.index, "force"]
        ratio = np.std(g["force"] - ref) / np.sqrt(np.mean(ref ** 2))
        assert 0.008 < ratio < 0.012          # 1 % of the RMS, 1000 samples: +/- 5 %


def test_the_rig_integrates_spencer_accurately():
    # LSODA at rtol 1e-8: halving the sample interval leaves the forces unchanged
    model = SpencerBoucWen()
    a = rig(model, amplitudes=[0.01], frequencies=[4.0], currents=[1.0], cycles=1,
                 sample_rate=400.0)
    b = rig(model, amplitudes=[0.01], frequencies=[4.0], currents=[1.0], cycles=1,
                 sample_rate=800.0)
    assert np.max(np.abs(a["force"].to_numpy() - b["force"].to_numpy()[::2])) < 1e-3


@pytest.mark.parametrize("bad, match", [
    ({"amplitudes": []}, "amplitudes"), ({"currents": [3.0]}, "currents"),
    ({"waveform": "square"}, "waveform"), ({"sample_rate": 50.0}, "sample_rate"),
    ({"noise": -0.1}, "noise")])
def test_rig_refuses_bad_arguments(bad, match):
    kw = {"amplitudes": [0.01], "frequencies": [4.0], "currents": [1.0], **bad}
    with pytest.raises(ValueError, match=match):
        rig(TanhDamper(), **kw)


# -- the tanh model ---------------------------------------------------------------
def test_the_tanh_inverse_gives_the_asked_force():
    d = TanhDamper()
    v = np.linspace(-0.3, 0.3, 41)
    x = np.linspace(-0.01, 0.01, 41)[::-1]
    state = x[None, :]
    low, high = d.state_force(state, v, 0.0), d.state_force(state, v, d.i_max)
    target = low + 0.37 * (high - low)
    i = d.state_current(target, v, state)
    assert np.max(np.abs(d.state_force(state, v, i) - target)) < 1e-9
    # out of reach: the nearest achievable force
    assert np.all(d.state_current(high + 500.0 * np.sign(v + 1e-9), v, state)[v > 0] == 2.0)


# -- files ---------------------------------------------------------------------------
def _as_report(data):
    return pd.DataFrame({"Test": data["test"], "t_ms": data["time"] * 1e3,
                         "Disp": data["displacement"] * 1e3, "Vel": data["velocity"] * 1e3,
                         "I": data["current"] * 1e3, "Load": data["force"] / 1e3})


COLUMNS = {"test": "Test", "time": "t_ms", "displacement": "Disp", "velocity": "Vel",
           "current": "I", "force": "Load"}
UNITS = {"time": "ms", "displacement": "mm", "velocity": "mm/s", "current": "mA",
         "force": "kN"}


def test_read_test_data_maps_names_and_units(clean, tmp_path):
    path = tmp_path / "report.csv"
    _as_report(clean).to_csv(path, index=False)
    back = read_test_data(path, columns=COLUMNS, units=UNITS)
    for name in ("time", "displacement", "velocity", "current", "force"):
        np.testing.assert_allclose(back[name], clean[name], rtol=1e-12, atol=1e-15)
    assert list(back["test"].unique()) == [0, 1, 2, 3]


def test_read_test_data_reads_parquet(clean, tmp_path):
    pytest.importorskip("pyarrow")
    path = tmp_path / "report.parquet"
    clean.to_parquet(path)
    back = read_test_data(path)
    np.testing.assert_array_equal(back["force"], clean["force"])
    assert set(back["waveform"]) == {"sine"}


def test_read_test_data_refuses_bad_files(clean, tmp_path):
    report = _as_report(clean)
    path = tmp_path / "r.csv"
    report.drop(columns="Load").to_csv(path, index=False)
    with pytest.raises(ValueError, match="'Load'.*missing"):
        read_test_data(path, columns=COLUMNS, units=UNITS)
    bad = report.copy()
    bad.loc[7, "Disp"] = np.nan
    bad.to_csv(path, index=False)
    with pytest.raises(ValueError, match="'Disp'.*NaN.*row 7"):
        read_test_data(path, columns=COLUMNS, units=UNITS)
    bad = report.copy()
    bad.loc[5, "t_ms"] = bad.loc[3, "t_ms"]
    bad.to_csv(path, index=False)
    with pytest.raises(ValueError, match="time must increase.*test 0"):
        read_test_data(path, columns=COLUMNS, units=UNITS)
    report.to_csv(path, index=False)
    with pytest.raises(ValueError, match="units\\['force'\\]"):
        read_test_data(path, columns=COLUMNS, units={**UNITS, "force": "kgf"})
    with pytest.raises(ValueError, match="csv or .parquet"):
        read_test_data(tmp_path / "r.xlsx")


# -- fitting ---------------------------------------------------------------------------
def _values(result, names):
    return np.array([result.parameters.loc[n, "value"] for n in names])


def test_fit_recovers_known_parameters_from_noiseless_data(clean):
    result = fit_damper(TanhDamper(OFF), clean, starts=1)
    names = [f.name for f in dataclasses.fields(TRUE)]
    np.testing.assert_allclose(_values(result, names),
                               [getattr(TRUE, n) for n in names], rtol=1e-6, atol=1e-6)
    assert result.errors["nrmse"].max() < 1e-7
    assert isinstance(result.model, TanhDamper) and result.model.has_inverse


def test_fit_recovers_noisy_parameters_within_the_confidence_interval():
    data = _rig(noise=0.01)
    result = fit_damper(TanhDamper(OFF), data, starts=2)
    table = result.parameters
    true = np.array([getattr(TRUE, n) for n in table.index])
    # the 95 % intervals cover the truth (seeded data; an interval is +/- 1.97 std)
    assert np.all((table["ci_low"] <= true) & (true <= table["ci_high"])), table
    assert np.all(table["std"] > 0)
    # residual NRMSE is the noise: 1 %
    assert result.errors["nrmse"].between(0.008, 0.012).all()
    assert len(result.starts) == 2


def test_the_fitted_model_reproduces_held_out_tests(clean):
    held_out = _rig(amplitudes=[0.0075], currents=[1.0])
    result = fit_damper(TanhDamper(OFF), clean, starts=1, validation=held_out)
    val = result.errors[result.errors["set"] == "validation"]
    assert len(val) == 1 and val["nrmse"].iloc[0] < 1e-6
    # and the fitted model itself, run on the rig, gives the held-out forces
    again = rig(result.model, amplitudes=[0.0075], frequencies=[2.0], currents=[1.0],
                     cycles=2, sample_rate=200.0)
    np.testing.assert_allclose(again["force"], held_out["force"], rtol=0, atol=1e-4)


def test_fit_choi_coefficients():
    data = _rig(ChoiPolynomialDamper(), currents=(0.0, 1.0, 2.0))
    start = ChoiPolynomialDamper("printed")
    result = fit_damper(start, data, starts=1)
    # the branch switch (a tanh over 0.1 m/s^2) is resolved to about 1 ms: a few % error
    assert result.errors["nrmse"].max() < 0.04
    assert isinstance(result.model, ChoiPolynomialDamper)
    assert "c_upper_6" in result.parameters.index
    # the returned model itself, run on the rig, gives the data's forces as closely
    again = _rig(result.model, currents=(0.0, 1.0, 2.0))
    for (_, g), (_, h) in zip(data.groupby("test"), again.groupby("test")):
        f = g["force"].to_numpy()
        error = np.sqrt(np.mean((h["force"].to_numpy() - f) ** 2) / np.mean(f ** 2))
        assert error < 0.04


def test_fit_plot_and_pre_yield(clean):
    result = fit_damper(TanhDamper(OFF), clean, starts=1, fit=["c0", "alpha1"])
    assert set(result.parameters.index[result.parameters["fitted"]]) == {"c0", "alpha1"}
    assert result.errors["pre_yield_nrmse"].notna().all()
    cplt = result.plot(tests=[0, 3])
    assert cplt.axes.shape == (2, 2)
    import matplotlib.pyplot as plt
    plt.close(cplt.figure)


@pytest.mark.slow
def test_fit_spencer_from_noiseless_data():
    true = SpencerBoucWen()
    data = rig(true, amplitudes=[0.01], frequencies=[2.0], currents=[0.0, 2.0],
               cycles=2, sample_rate=1000.0)
    p = true.parameters
    off = dataclasses.replace(p, c0a=1.2 * p.c0a, alpha_b=0.8 * p.alpha_b, gamma=1.2 * p.gamma)
    result = fit_damper(SpencerBoucWen(off), data, starts=1,
                        fit=["c0a", "c0b", "alpha_a", "alpha_b", "gamma", "beta", "k1", "x0"])
    # the replay (ROS3 at 0.25 ms) is within about 1e-4 of the rig's LSODA: noiseless
    # data are fitted to that level, and the well-determined parameters to a few 1e-4
    assert result.errors["nrmse"].max() < 3e-4
    for name in ("c0a", "alpha_a", "alpha_b", "gamma"):
        assert result.parameters.loc[name, "value"] == pytest.approx(getattr(p, name),
                                                                     rel=3e-3)


# -- bad input -------------------------------------------------------------------------
def test_fit_refuses_bad_input(clean):
    with pytest.raises(ValueError, match="lacks the column.*force"):
        fit_damper(TanhDamper, clean.drop(columns="force"))
    nan = clean.copy()
    nan.loc[10, "velocity"] = np.nan
    with pytest.raises(ValueError, match="'velocity'.*row 10"):
        fit_damper(TanhDamper, nan)
    back = clean.copy()
    back.loc[4, "time"] = 0.0
    with pytest.raises(ValueError, match="time must increase"):
        fit_damper(TanhDamper, back)
    with pytest.raises(ValueError, match="alpha1.*single current level"):
        fit_damper(TanhDamper, clean[clean["test"] == 0])
    with pytest.raises(ValueError, match="bounds of 'c0'.*exclude its start"):
        fit_damper(TanhDamper, clean, bounds={"c0": (3000.0, 4000.0)})
    with pytest.raises(ValueError, match="no parameter 'c2'"):
        fit_damper(TanhDamper, clean, fit=["c0", "c2"])
    with pytest.raises(ValueError, match="'n' shapes its equations and cannot be fitted"):
        fit_damper(SpencerBoucWen, clean, fit=["c0a", "n"])
    with pytest.raises(ValueError, match="bounds: .*no parameter 'gamma'"):
        fit_damper(TanhDamper, clean, bounds={"gamma": (0.0, 1.0)})
    with pytest.raises(TypeError, match="data must be a pandas.DataFrame"):
        fit_damper(TanhDamper, clean.to_numpy())
    with pytest.raises(TypeError, match="dataclass 'parameters'"):
        fit_damper(ChoiPolynomialDamper().with_branch(), clean)
    with pytest.raises(TypeError, match="DamperModel"):
        fit_damper(object(), clean)


def test_row_weights_follow_their_rows_in_interleaved_data(clean):
    # the tests' rows interleaved (each test's own order kept): weights given per row
    # of that frame weigh the same samples as weights by test
    mixed = clean.sort_values(["time", "test"], kind="stable").reset_index(drop=True)
    first = clean["test"].iloc[0]
    by_row = np.where(mixed["test"] == first, 0.0, 1.0)
    rows = fit_damper(TanhDamper(OFF), mixed, starts=1, fit=["c0", "alpha1"], weights=by_row)
    tests = fit_damper(TanhDamper(OFF), clean, starts=1, fit=["c0", "alpha1"],
                       weights={first: 0.0})
    assert rows.parameters["value"].to_dict() == pytest.approx(
        tests.parameters["value"].to_dict(), rel=1e-9)


def test_validation_data_is_replayed_at_its_own_sub_steps():
    # held-out tests sampled 4 times more coarsely than the fit data: replayed with the
    # fit data's sub-steps their Bouc-Wen steps would be 4 times the model's limit
    true = SpencerBoucWen()
    fine = rig(true, amplitudes=[0.01], frequencies=[2.0], currents=[0.0, 1.0], cycles=1,
               sample_rate=4000.0)
    coarse = rig(true, amplitudes=[0.01], frequencies=[2.0], currents=[0.5], cycles=1,
                 sample_rate=1000.0)
    result = fit_damper(true, fine, starts=1, fit=["c0a"], validation=coarse, max_nfev=2)
    # the true model, at the truth: the errors are the replay's own, about 2e-5 at the
    # model's step limit (the fit tests' too), about 3e-4 at 4 times it
    val = result.errors[result.errors["set"] == "validation"]
    assert val["nrmse"].max() < 1e-4

"""Hostile input, round two: the public API added since the first round (property tests).

The rules of :mod:`test_properties` hold for the roads, ``simulate_batch``'s
parameters, the comfort and road-holding measures, the frequency-response
functions, the faults and the failsafe, :func:`mrcontrol.metric_gradient`,
mutated ``.fis`` texts, studies (their specs, runs, summaries and plots),
:meth:`Comparison.to_pandas` and the command line. One call with one hostile
argument (or a valid call of extreme but finite values) must end in

- a ``ValueError`` or ``TypeError`` (an ``OSError`` only for a path that
  cannot be opened), whose message names the argument where one was replaced;
- or a result without NaN or infinity (from finite input), in the promised
  range where there is one (a crest factor is at least 1);

never another exception, never a ``RuntimeWarning`` of the package (an
error by the project's pytest settings), and never a call longer than
:data:`CALL_BUDGET` seconds (``SIGALRM``). The command line answers hostile
``argv`` with exit status 2 and one line on stderr, before any simulation.

Every test is deterministic (``derandomize=True``) and has no deadline (a
loaded machine is slow, the alarm catches hangs). Each area has a quick test
in the default run and its bulk under ``@pytest.mark.slow``: 12,481 generated
hostile inputs in all, 811 of them in the default run
(:func:`test_the_hostile_input_count`, computed from the settings).
"""

import contextlib
import functools
import io
import math
import signal
import warnings

import control
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from test_properties import _nonfinite

import mrcontrol
from mrcontrol import analysis, loop, metrics, roads, studies
from mrcontrol.cli import main

#: Seconds one call may take before it counts as a hang.
CALL_BUDGET = 20.0

#: The least number of generated hostile inputs, over all the tests of this module.
LEAST_TOTAL = 8000

_SETTINGS = dict(derandomize=True, deadline=None, database=None,
                 suppress_health_check=list(HealthCheck))


def fuzz(default, slow):
    """Two tests of one body ``body(data)``: ``default`` examples, and ``slow`` under the mark.

    The slow twin is ``<name>_slow`` in this module.
    """
    def decorate(body):
        name = body.__name__
        quick = settings(max_examples=default, **_SETTINGS)(given(st.data())(body))
        bulk = settings(max_examples=slow, **_SETTINGS)(given(st.data())(body))
        globals()[f"{name}_slow"] = pytest.mark.slow(bulk)
        return quick
    return decorate


class _Hang(Exception):
    pass


def _alarm(*_):
    raise _Hang()


@pytest.fixture(autouse=True)
def _hang_alarm():
    previous = signal.signal(signal.SIGALRM, _alarm)
    yield
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, previous)


def nonfinite(obj):
    """A NaN or infinity inside a result, or ``None``: :func:`test_properties._nonfinite`'s

    check, and the metric columns of tables, responses, comparisons and roads at far times.
    """
    if isinstance(obj, pd.DataFrame):              # metric columns (missing speed is NA)
        columns = [c for c in obj.columns if c in mrcontrol.METRICS or ":" in str(c)]
        return _nonfinite(obj[columns].to_numpy(dtype=float)) if columns else None
    if isinstance(obj, control.TimeResponseData):
        return _nonfinite([np.asarray(obj.outputs), np.asarray(obj.time)])
    if isinstance(obj, studies.Comparison):
        return _nonfinite(obj.table.values)
    if isinstance(obj, mrcontrol.Road):
        heights = np.asarray(obj(np.array([0.0, 0.3, 1.0, 7.0, 1e6, 1e308, -1e308])))
        return _nonfinite(heights) and f"road heights {heights}" or _nonfinite(obj)
    return _nonfinite(obj)


def outcome(function, *args, names=(), nan_in=False, **kwargs):
    """Call once: ``None`` after a ValueError/TypeError (naming one of ``names``), else the result.

    The result must hold no NaN or infinity, unless the input did (``nan_in``).
    """
    signal.setitimer(signal.ITIMER_REAL, CALL_BUDGET)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)     # advice, not an answer
            warnings.filterwarnings("error", category=RuntimeWarning)
            result = function(*args, **kwargs)
    except (ValueError, TypeError) as error:
        assert not names or any(n in str(error) for n in names), (
            f"{type(error).__name__} does not name {names}: {error}")
        return None
    except _Hang:
        pytest.fail(f"{getattr(function, '__name__', function)} ran longer than {CALL_BUDGET} s")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        plt.close("all")
    bad = None if nan_in else nonfinite(result)
    assert bad is None, f"{getattr(function, '__name__', function)} answered {bad}"
    return result


# --- hostile values --------------------------------------------------------------------

_SPECIAL = [math.nan, math.inf, -math.inf, 0, 0.0, -0.0, -1.0, 1e-300, 5e-324, 1e300,
            1.7e308, 2**63, 10**400, -(10**30), True, False, None, "1.0", "", "nan", 1j,
            np.float32("nan"), np.int64(-3), np.array([1.0, 2.0]), np.zeros((2, 2)), [],
            [1.0], {}, object()]
NUMBER = st.one_of(st.sampled_from(_SPECIAL), st.floats(), st.integers(-10**20, 10**20),
                   st.floats(-1e-6, 1e-6))
#: Finite floats over the whole range (valid types, extreme values).
FINITE = st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                   st.sampled_from([1e-300, 1e300, -1e300, 1e160, 1e-160, 0.0]))
TEXT = st.one_of(st.text(max_size=6), st.sampled_from(["", " ", "nan", "C ", "c", "Z", "Wk ",
                                                      "rms:", "rms:nope", ":a_p", "passive "]))
ARRAYS = st.one_of(
    st.lists(NUMBER, max_size=4),
    st.builds(np.full, st.sampled_from([(0,), (1,), (3,), (2, 2), (2, 1, 2)]),
              st.sampled_from([0.0, math.nan, math.inf, 1e308, -1.0, 1e-300])),
    st.lists(FINITE, min_size=1, max_size=5).map(np.array))
HOSTILE = st.one_of(NUMBER, TEXT, ARRAYS, st.dictionaries(TEXT, NUMBER, max_size=2))


#: Size arguments and the ranges (low, high) where a value is valid but slow to honour
#: (a long simulation is no hang): such draws are skipped.
_COSTLY = {"duration": (0.06, 1e7), "dt": (0.0, 2e-4), "step": (0.0, 2e-4), "n": (20, 1e8),
           "seeds": (4, 1e8), "cycles": (3, 1e9), "settle_cycles": (3, 1e9),
           "settle_time": (0.5, 1e9), "components": (64, 1e9), "count": (1000, 1e9),
           "chunk_size": (0, 1)}


def _costly(name, value):
    """Whether ``value`` of argument ``name`` is valid but slow (see :data:`_COSTLY`)."""
    low, high = _COSTLY.get(name, (math.inf, math.inf))
    if isinstance(value, (str, bytes, bool, np.bool_)):
        return False
    try:
        return low < float(value) < high
    except (TypeError, ValueError, OverflowError):
        return False


def _replace(data, valid, hostile=HOSTILE, skip=None):
    """``(kwargs, name)``: the valid keyword arguments with one of them hostile.

    A valid but slow value (:func:`_costly`) or a value ``skip`` excludes (``(name,
    predicate)`` pairs) is not drawn.
    """
    name = data.draw(st.sampled_from(sorted(valid)), label="argument")
    kwargs = dict(valid)
    kwargs[name] = value = data.draw(hostile, label=name)
    assume(not _costly(name, value))
    assume(not any(name == gap and known(value) for gap, known in skip or ()))
    return kwargs, name


# --- roads ---------------------------------------------------------------------------

_ROADS = {
    roads.step: dict(height=0.1, t0=0.5),
    roads.bump: dict(height=0.1, length=2.0, speed=10.0, t0=0.5),
    roads.bump_train: dict(height=0.05, length=1.0, speed=10.0, spacing=5.0, count=5, t0=0.5),
    roads.pothole: dict(depth=0.05, length=0.5, speed=10.0, t0=0.5, edge=0.05),
    roads.sine_road: dict(amplitude=0.01, frequency=1.0, t0=0.0, cycles=3),
    roads.chirp_road: dict(amplitude=0.01, f_start=0.5, f_end=20.0, duration=2.0, t0=0.0,
                           method="linear"),
    roads.iso8608_road: dict(road_class="C", speed=20.0, length=10.0, seed=0, n_min=0.011,
                             n_max=2.83, waviness=2.0, zero_start=True),
    roads.measured_road: dict(distance=[0.0, 1.0, 2.5], height=[0.0, 0.01, -0.02], speed=10.0),
}
_ROAD_FACTORIES = sorted(_ROADS, key=lambda f: f.__name__)


@fuzz(120, 1500)
def test_road_constructors(data):
    factory = data.draw(st.sampled_from(_ROAD_FACTORIES), label="road")
    kwargs, name = _replace(data, _ROADS[factory], st.one_of(HOSTILE, FINITE))
    road = outcome(factory, **kwargs, names=tuple(kwargs))   # a range may name another
    assert road is None or isinstance(road, mrcontrol.Road)


@fuzz(60, 1000)
def test_roads_at_any_time(data):
    factory = data.draw(st.sampled_from(_ROAD_FACTORIES), label="road")
    road = factory(**_ROADS[factory])
    t = data.draw(st.one_of(FINITE, st.lists(FINITE, max_size=4).map(np.array), NUMBER))
    height = outcome(road, t, names=("t",))
    if height is not None:
        assert np.shape(height) == np.shape(t)


@fuzz(40, 800)
def test_iso8608_psd(data):
    kwargs, name = _replace(data, dict(road_class="C", n=0.1, waviness=2.0),
                            st.one_of(HOSTILE, FINITE, FINITE.map(abs)))
    road_class = kwargs.pop("road_class")
    psd = outcome(roads.iso8608_psd, road_class, kwargs.pop("n"), **kwargs,
                  names=(name, "order", "road_class"))
    assert psd is None or np.all(np.asarray(psd) >= 0)     # 0: below the smallest float


# --- comfort and road-holding measures -----------------------------------------------

_T = np.arange(2600) * 1e-3
_SHAPES = {"sine": np.sin(2 * np.pi * 3.0 * _T), "constant": np.ones_like(_T),
           "zero": np.zeros_like(_T), "spike": (np.arange(_T.size) == 1300).astype(float),
           "noise": np.random.default_rng(0).standard_normal(_T.size),
           "ramp": _T / _T[-1]}
_MEASURES = {"weighted_rms": metrics.weighted_rms, "vdv": metrics.vdv, "mtvv": metrics.mtvv,
             "crest_factor": metrics.crest_factor, "rms": metrics.rms, "peak": metrics.peak,
             "running_rms": metrics.running_rms, "apply_weighting": metrics.apply_weighting}


def _response(values, name="a_p"):
    labels = [*mrcontrol.model.OUTPUT_NAMES, "F_MR", "i"]
    outputs = np.tile(np.sin(2 * np.pi * _T), (len(labels), 1)) * 0.01
    outputs[labels.index(name)] = values
    outputs[labels.index("tyre_force")] += 3000.0
    return control.TimeResponseData(_T, outputs, output_labels=labels, issiso=False)


@fuzz(40, 700)
def test_measures_of_extreme_finite_signals(data):
    """Samples of any magnitude (1e-300 to 1e300): a finite measure, or a clear refusal."""
    shape = data.draw(st.sampled_from(sorted(_SHAPES)), label="shape")
    scale = data.draw(st.one_of(st.sampled_from([1e-300, 1e-160, 1e160, 1e300, -1e300, 1.0]),
                                st.floats(-300, 300).map(lambda e: 10.0**e)), label="scale")
    measure = data.draw(st.sampled_from(sorted(_MEASURES)), label="measure")
    as_array = data.draw(st.booleans(), label="as array")
    values = _SHAPES[shape] * scale
    source = (values, None) if as_array else (_response(values), "a_p")
    options = {"dt": 1e-3} if as_array else {}
    if measure in ("rms", "peak"):
        options = {}
        source = (_response(values), "a_p")
    result = outcome(_MEASURES[measure], *source, **options, names=("data",))
    if result is None:
        return
    if measure == "crest_factor":
        assert result >= 1.0 - 1e-12
    if measure in ("weighted_rms", "vdv", "mtvv", "rms", "peak"):
        assert result >= 0.0


_RESPONSE = _response(np.sin(2 * np.pi * 3.0 * _T))
_MEASURE_OPTIONS = {
    metrics.weighted_rms: dict(name="a_p", weighting="Wk", dt=None, discard=0.0),
    metrics.vdv: dict(name="a_p", weighting="Wd", dt=None, discard=0.1),
    metrics.mtvv: dict(name="a_p", weighting="Wk", window=1.0, dt=None, discard=0.0),
    metrics.crest_factor: dict(name="a_p", weighting="Wk", dt=None, discard=0.0),
    metrics.running_rms: dict(name="a_p", weighting="Wk", window=0.5, dt=None, discard=0.0),
    metrics.rms: dict(name="a_p", t_range=(0.1, 2.0)),
    metrics.peak: dict(name="a_p", t_range=(0.1, 2.0)),
    metrics.tyre_load_ratio: dict(car=None, params=None, static_load=3000.0,
                                  name="tyre_force", t_range=None),
    metrics.tyre_off_ground_time: dict(car=None, params=None, static_load=3000.0,
                                       name="tyre_force"),
    metrics.damper_power: dict(force="F_MR", velocity="v_rel", t_range=None),
    metrics.static_tyre_load: dict(car=None, static_load=3000.0, params=None),
    metrics.comfort_reaction: dict(a_w=0.5),
    metrics.evaluate_metric: dict(name="rms:a_p"),
    metrics.evaluate_metrics: dict(names=["rms:a_p", "vdv"]),
}
_WITHOUT_DATA = {metrics.static_tyre_load, metrics.comfort_reaction}
_MEASURE_FUNCTIONS = sorted(_MEASURE_OPTIONS, key=lambda f: f.__name__)


@fuzz(60, 900)
def test_measure_options(data):
    function = data.draw(st.sampled_from(_MEASURE_FUNCTIONS), label="measure")
    kwargs, name = _replace(data, _MEASURE_OPTIONS[function],
                            st.one_of(HOSTILE, FINITE, st.sampled_from(
                                [mrcontrol.QuarterCarParams(), {"plant_m_s": 1e-300},
                                 {"plant_m_s": math.nan}, {"nope": 1.0}, (2.0, 0.1),
                                 (0.0, 1e300), (-1.0, 0.5), (1.0,), "Wd", "Wf", "a_s"])))
    args = () if function in _WITHOUT_DATA else (_RESPONSE,)
    if function in (metrics.evaluate_metric, metrics.evaluate_metrics):
        args, kwargs = (_RESPONSE, kwargs.pop(name)), {}
    outcome(function, *args, **kwargs, names=(name, "static", "car", "params", "signal",
                                              "metric", "weighting", "output"))


# --- frequency response --------------------------------------------------------------

_CAR = mrcontrol.quarter_car()
_FIELDS = [f for f in mrcontrol.QuarterCarParams.__dataclass_fields__]


@fuzz(40, 500)
def test_linear_transmissibility(data):
    field = data.draw(st.sampled_from(_FIELDS), label="field")
    value = data.draw(st.one_of(FINITE.map(abs), NUMBER), label="value")
    kwargs, name = _replace(data, dict(outputs=("x_p", "a_p"), omega=np.array([1.0, 60.0])),
                            st.one_of(HOSTILE, st.lists(FINITE, min_size=1, max_size=3)))
    try:
        car = mrcontrol.QuarterCarParams(**{field: value})
    except (ValueError, TypeError):
        car = None
    outcome(analysis.transmissibility, car, **kwargs, names=(name, field, "car"))


_SINE = dict(frequencies=[8.0], amplitude=0.01, outputs=("x_p",), cycles=1, settle_cycles=1,
             settle_time=0.0, engine="numpy", params=None, dt=None, step=None)
_RANDOM = dict(roads=[roads.sine_road(0.01, 5.0)], duration=0.4, outputs=("x_p",),
               nperseg=64, discard=0.1, engine="numpy", params=None, dt=0.002, step=None)


@fuzz(12, 300)
def test_stepped_sine_transmissibility(data):
    kwargs, name = _replace(data, _SINE, st.one_of(HOSTILE, st.sampled_from(
        [[1e-12], [1e6], [4.0, 8.0, math.nan], [[8.0]], {"plant_m_s": [300.0, 400.0]},
         {"plant_m_s": 1e-300}, {"nope": 1.0}, 10**9, 1e-12])))
    outcome(analysis.stepped_sine_transmissibility, _CAR, **kwargs,
            names=(name, "frequenc", "step", "params", "plant_m_s"))


@fuzz(12, 300)
def test_random_road_transmissibility(data):
    kwargs, name = _replace(data, _RANDOM, st.one_of(HOSTILE, st.sampled_from(
        [[roads.step(0.0)], [roads.step(0.01, 0.0)], [roads.sine_road(0.0)], [None],
         [roads.sine_road(1e-300, 5.0)], 1e-12, 10**9, {"plant_m_s": [300.0, 400.0]}])))
    outcome(analysis.random_road_transmissibility, _CAR, **kwargs,
            names=(name, "road", "step", "params", "plant_m_s", "nperseg", "discard"))


@fuzz(5, 60)
def test_plot_transmissibility(data):
    kwargs, name = _replace(data, dict(data=None, phase=False, Hz=True, dB=False, ax=None,
                                       title=None, figsize=None))
    outcome(analysis.plot_transmissibility, **kwargs, names=(name,))


# --- faults, failsafe, simulate_batch, metric_gradient -------------------------------

_FAULTS = {
    loop.sensor_noise: dict(signal="a_s", rms=0.1, bandwidth=100.0, seed=0, components=8),
    loop.sensor_bias: dict(signal="a_s", offset=0.1),
    loop.sensor_drift: dict(signal="a_s", rate=0.1, t_start=0.0),
    loop.sensor_dropout: dict(signal="a_s", t_start=0.1, duration=0.2, mode="hold",
                              hold_time_constant=0.001),
    loop.sensor_delay: dict(signal="a_s", delay=0.01, order=4, method="lags"),
    loop.driver_stuck: dict(current=1.0, t_start=0.0, i_max=2.0),
    loop.slow_coil: dict(time_constant=0.05),
    loop.mr_effect_lost: dict(t_start=0.0),
    loop.failsafe: dict(grace_time=0.05, safe_current=0.5, i_max=2.0, time_constant=0.001),
}
_FAULT_FACTORIES = sorted(_FAULTS, key=lambda f: f.__name__)


@fuzz(80, 1000)
def test_faults_and_failsafe(data):
    factory = data.draw(st.sampled_from(_FAULT_FACTORIES), label="fault")
    kwargs, name = _replace(data, _FAULTS[factory], st.one_of(HOSTILE, FINITE))
    block = outcome(factory, **kwargs, names=tuple(kwargs))
    if block is None or kwargs.get("mode") == "nan":
        return                                   # a dropout to NaN outputs NaN: its purpose
    x = np.zeros(block.nstates)
    u = np.full(block.ninputs, 0.5)
    for t in (0.0, 0.15, 1.0):
        y = outcome(block.output, t, x, u)
        assert y is not None and nonfinite(np.asarray(y, dtype=float)) is None, (t, y)


_BATCH = dict(roads=[roads.step(0.01, 0.001)] * 2, duration=0.004, params=None,
              engine="numpy", outputs=None, dt=0.001, step=None, n=None, inputs=None,
              x0=None, road_input="x_r", return_states=False, solver=None)
_BATCH_VALUES = st.one_of(HOSTILE, st.sampled_from(
    [{"plant_m_s": [300.0, 400.0, 500.0]}, {"plant_m_s": np.full((2, 2), 300.0)},
     {"plant_m_s": [300.0, math.nan]}, {"plant_m_s": 1e-300}, {"plant_c_s": 1e308},
     {"plant_k_t": [1e300, 1e300]}, {"plant_m_s": "heavy"}, {"nope": 1.0}, {1: 1.0},
     ["x_p", "nope"], ["x_p", "x_p"], [], 3, 10**9, 10**18, np.zeros(7), np.zeros((2, 6)),
     np.full(6, 1e308), ["i_cmd", 1.0], "x_p", "rk4", "nope", 1e-12, 1e-300]))


@fuzz(50, 800)
def test_simulate_batch_parameters(data):
    kwargs, name = _replace(data, _BATCH, _BATCH_VALUES)
    outcome(mrcontrol.simulate_batch, _CAR, **kwargs,
            names=(name, "scenario", "diverged", "step", "plant_", "road", "output"))


_SIMULATE = dict(road=roads.step(0.02, 0.02), duration=0.05, engine="python-control",
                 params=None, dt=0.01, solve_ivp_method=None, solve_ivp_kwargs=None,
                 inputs=None, x0=None)
_SOLVER_VALUES = st.one_of(HOSTILE, st.fixed_dictionaries({}, optional={
    "atol": NUMBER, "rtol": NUMBER, "max_step": NUMBER, "first_step": NUMBER,
    "method": TEXT}), st.sampled_from(["RK45", "LSODA", "rk4", "Euler", {"nope": 1}]),
    _BATCH_VALUES)


@fuzz(10, 300)
def test_simulate_solver_options(data):
    kwargs, name = _replace(data, _SIMULATE, _SOLVER_VALUES)
    outcome(mrcontrol.simulate, _CAR, **kwargs,
            names=(name, "diverged", "step", "plant_", "road", "solve_ivp"))


def _not_a_positive_float(value):
    """True unless ``value`` is a positive float (or int) below 1e300: one that may be valid."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return True
    return not 0 < value < 1e300


_GRADIENT = dict(road=roads.step(0.01, 0.001), duration=0.01, metric="rms:x_p",
                 params={"plant_m_s": 350.0}, dt=0.001, step=None, x0=None, road_input="x_r",
                 return_value=False, solver=None)


@fuzz(3, 60)
def test_metric_gradient(data):
    """Refusals only: each hostile value below is invalid (a valid call compiles, seconds)."""
    bad = st.one_of(NUMBER.filter(_not_a_positive_float),
                    st.sampled_from([{"plant_m_s": math.nan}, {"nope": 1.0}, {}, "rms:nope",
                                     {"plant_m_s": [1.0, 2.0]}, "yes", np.zeros(3)]))
    kwargs, name = _replace(data, {k: v for k, v in _GRADIENT.items() if k != "return_value"},
                            bad)
    if kwargs[name] is None and name in ("step", "x0", "solver"):
        return                                   # valid: a default
    assert outcome(mrcontrol.metric_gradient, _CAR, **kwargs,
                   names=(name, "plant_m_s", "metric")) is None, (name, kwargs[name])


# --- .fis mutations ------------------------------------------------------------------

_FIS_TEXT = mrcontrol.fuzzy.format_fis(mrcontrol.paper.paper_fuzzy_system()).splitlines()
_TOKENS = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e999", "-1e308", "0", "-0", "",
                                     "'", "[", "]", "=", ",", ":", "1e-320", "9" * 40, "x",
                                     "'trimf'", "'nope'", "-1", "5", "0.5", "\t", "1,1"]),
                    st.text(max_size=4))


def _mutate(data, lines):
    kind = data.draw(st.sampled_from(["token", "delete", "duplicate", "swap", "insert"]))
    lines, i = list(lines), data.draw(st.integers(0, len(lines) - 1), label="line")
    if kind == "token":
        tokens = lines[i].replace("[", " [ ").replace("]", " ] ").split(" ")
        j = data.draw(st.integers(0, len(tokens) - 1), label="token")
        tokens[j] = data.draw(_TOKENS, label="new token")
        lines[i] = " ".join(tokens).replace(" [ ", "[").replace(" ] ", "]")
    elif kind == "delete":
        del lines[i]
    elif kind == "duplicate":
        lines.insert(i, lines[i])
    elif kind == "swap":
        j = data.draw(st.integers(0, len(lines) - 1))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines.insert(i, data.draw(_TOKENS) + data.draw(st.sampled_from(["=", "", "=1", "]"])))
    return lines


@fuzz(60, 800)
def test_mutated_fis_texts(data):
    lines = _FIS_TEXT
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        lines = _mutate(data, lines)
    fis = outcome(mrcontrol.fuzzy.parse_fis, "\n".join(lines))
    if fis is None:
        return
    x = data.draw(st.lists(FINITE, min_size=2, max_size=2), label="inputs")
    value = outcome(fis.evaluate, *x)
    if value is not None:
        lo, hi = fis.outputs[0].universe
        assert lo <= value <= hi


# --- studies ------------------------------------------------------------------------

_SPEC = {"controllers": ["passive", "skyhook"], "roads": [{"kind": "paper_step"}],
         "speeds": [20.0], "seeds": [0], "duration": 0.1, "dt": 0.002, "step": 0.001,
         "metrics": ["rms:a_p"], "engine": "numpy", "params": {}}
_JSONISH = st.recursive(
    st.one_of(st.none(), st.booleans(), NUMBER.filter(lambda v: isinstance(v, (int, float))),
              TEXT),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(TEXT, inner, max_size=3),
    max_leaves=6)
_SPEC_VALUES = st.one_of(_JSONISH, st.sampled_from([
    [{"kind": "iso8608", "road_class": "C", "length": 1e9}], [{"kind": "nope"}],
    [{"kind": "measured", "distance": [0, 1], "height": [0, 0], "file": "x.csv"}],
    [{"kind": "paper_step", "nope": 1}], [{}], {"plant_m_s": [300.0, math.nan]},
    {"plant_m_s": [1e-300]}, {"controller_c_sky": [1e308]}, {"nope": [1.0]}, 10**12,
    ["passive", "passive"], ["nope"], [{"name": "skyhook", "c_sky": "x"}], 1e-12,
    [0, -1], [10**20], ["rms:nope"], ["rms:a_p", "rms:a_p"]]))


def _spec_dict(data):
    spec = {k: (list(v) if isinstance(v, list) else v) for k, v in _SPEC.items()}
    action = data.draw(st.sampled_from(["replace", "replace", "drop", "add"]), label="action")
    key = data.draw(st.sampled_from(sorted(spec)), label="key")
    if action == "replace":
        spec[key] = data.draw(_SPEC_VALUES, label=key)
    elif action == "drop":
        del spec[key]
    else:
        spec[data.draw(TEXT, label="new key")] = data.draw(_JSONISH)
    return spec, key


@fuzz(100, 1000)
def test_study_specs_from_dicts(data):
    spec, key = _spec_dict(data)
    result = outcome(studies.StudySpec.from_dict, spec)
    if result is not None:                       # a valid spec round-trips
        assert studies.StudySpec.from_dict(result.to_dict()) == result
        assert studies.StudySpec.from_toml(result.to_toml()) == result


_STUDY = dict(controllers=["passive"], roads=[{"kind": "paper_step"}], speeds=(20.0,),
              params=None, seeds=(0,), duration=0.05, metrics=("rms:a_p",), chunk_size=256,
              output=None, engine="numpy", progress=None, dt=0.002, step=0.001,
              overwrite=False, retries=3, connect_timeout=10.0, on_chunk=None)


@fuzz(8, 200)
def test_study_arguments(data):
    kwargs, name = _replace(data, _STUDY, st.one_of(HOSTILE, _SPEC_VALUES))
    if name == "output" and isinstance(kwargs[name], str):
        kwargs[name] = "/proc/nonexistent/" + kwargs[name]
    try:
        outcome(studies.study, **kwargs, names=())
    except OSError:
        assert name == "output"


@functools.cache
def _table():
    """A small study's table: two controllers, two masses, two seeds of a random road."""
    return studies.study(["passive", "skyhook"], roads=[{"kind": "iso8608", "class": "C"}],
                         speeds=(20.0,), seeds=(0, 1), duration=0.6, dt=0.002, step=0.001,
                         engine="numpy", metrics=("rms:a_p", "rms:x_p"),
                         params={"plant_m_s": [300.0, 400.0]})


_SUMMARIES = {
    studies.study_summary: dict(metrics=None, by=None, percentiles=(5, 50, 95)),
    studies.study_ranking: dict(metric="rms:a_p", by=None, lower_is_better=True),
    studies.study_improvement: dict(baseline="passive", metrics=None, by=None),
    studies.plot_study_boxes: dict(metric="rms:a_p", by=None, facet=None, ax=None),
    studies.plot_study_speed: dict(metric="rms:a_p", road=None, ax=None, percentiles=(5, 95)),
}
_SUMMARY_FUNCTIONS = sorted(_SUMMARIES, key=lambda f: f.__name__)
_TABLE_VALUES = st.one_of(HOSTILE, st.sampled_from(
    ["plant_m_s", "controller", "road", "speed", "seed", "scenario", ["controller", "road"],
     ["nope"], ["rms:a_p", "rms:nope"], (50,), (100, 0), (-1, 50), (50, 50), (0, 100), "skyhook",
     "nope", "rms:x_p"]))


@fuzz(15, 300)
def test_study_summaries(data):
    table = _table()
    function = data.draw(st.sampled_from(_SUMMARY_FUNCTIONS), label="summary")
    kwargs, name = _replace(data, _SUMMARIES[function], _TABLE_VALUES)
    if data.draw(st.booleans(), label="hostile table"):
        name, frame = "table", data.draw(st.sampled_from([
            table.drop(columns="controller"), table.iloc[:0], table.assign(**{"rms:a_p": "x"}),
            table.assign(**{"rms:a_p": math.nan}), table.to_dict(), None, table.iloc[:1]]))
        kwargs = dict(_SUMMARIES[function])
    else:
        frame = table
    result = outcome(function, frame, **kwargs, names=(), nan_in=True)    # checked here
    if isinstance(result, pd.DataFrame) and name != "table":
        if function is studies.study_summary:    # std of one scenario: NaN, documented
            once = result.xs("n", axis=1, level=1) < 2
            for metric in once.columns:
                result = result.drop(columns=[(metric, "std")]) if once[metric].any() \
                    else result
        assert nonfinite(result.select_dtypes("number").to_numpy(dtype=float)) is None


_COMPARE = dict(road=roads.step(0.01, 0.01), duration=0.05, baseline="passive",
                metrics=("rms:a_p",), engine="numpy", dt=0.001, params=None, speed=None,
                seed=None, solve_ivp_kwargs=None)
_COMPARISON = studies.compare(["passive", "skyhook"], **_COMPARE)


@fuzz(8, 200)
def test_compare_arguments(data):
    kwargs, name = _replace(data, _COMPARE, st.one_of(HOSTILE, st.sampled_from(
        [{"plant_m_s": [300.0, 400.0]}, {"nope": 1.0}, "iso8608:C", "C", {"kind": "nope"},
         ["rms:nope"], "skyhook", 1e-12, 10**9])))
    controllers = data.draw(st.one_of(st.just(["skyhook"]), st.sampled_from(
        [[], ["nope"], "skyhook", [None], {"a": "b"}, ["skyhook", "skyhook"]])))
    result = outcome(studies.compare, controllers, **kwargs, names=())
    if result is not None:
        frame = result.to_pandas()
        assert len(frame) == len(result.table.values) and nonfinite(frame) is None


def test_compare_to_pandas_takes_no_arguments_and_is_finite():
    frame = _COMPARISON.to_pandas()
    assert nonfinite(frame) is None and set(frame.controller) == {"passive", "skyhook"}
    with pytest.raises(TypeError):
        _COMPARISON.to_pandas("wide")


_ON_ROADS = dict(road_classes=("C",), speeds=(20,), duration=0.05, seeds=(0,),
                 metrics=("tyre_load_ratio",), engine="numpy", outputs=None, dt=0.001,
                 as_frame=None, params=None)


@fuzz(8, 200)
def test_compare_on_roads_arguments(data):
    kwargs, name = _replace(data, _ON_ROADS, st.one_of(HOSTILE, st.sampled_from(
        [("Z",), ("c",), (), (0,), (-1,), (1e9,), (10**12,), ("vdv", "nope"), 1e-12])))
    outcome(studies.compare_on_roads, ["skyhook"], **kwargs, names=())


@fuzz(20, 150)
def test_read_study_of_what_is_not_a_path(data):
    value = data.draw(st.one_of(NUMBER, ARRAYS), label="output")
    try:
        outcome(studies.read_study, value, names=("output",))
    except OSError:
        assert isinstance(value, (str, bytes))


# --- the command line -----------------------------------------------------------------

#: Option values that must be refused, per option of ``mrcontrol compare``.
_REFUSED = {
    "--duration": ["abc", "nan", "inf", "-inf", "-1", "0", "1e999", "", "0x10", "1e12",
                   "0.2"],
    "--speed": ["nan", "-3", "0", "inf", "abc", "1e9", ""],
    "--seeds": ["4-2", "-1", "a", "", "1e3", "0-", "1.5", ",", "0-99999999999999"],
    "--controllers": ["", ",", "nope", "skyhook,nope", " , "],
    "--metrics": ["nope", "rms:nope", ",", "rms:a_p,nope"],
    "--road": ["cobbles", "iso8608:Z", "", "iso8608:", "measured", "sine:", "Z"],
    "--engine": ["fortran", "", "NUMPY"],
    "--damper": ["steel", ""],
    "--output": ["x.txt", "/proc/nonexistent/x.csv", "x", ".", "/"],
}
_VALID = {"--duration": "0.6", "--controllers": "skyhook", "--engine": "numpy",
          "--metrics": "rms:a_p", "--damper": "paper", "--road": "step"}
_OTHER_ARGV = [["tune", "nope"], ["tune", "skyhook", "--seed", "x"], ["paper", "--table"],
               ["paper", "--plots", "/proc/nonexistent"], ["study", "/proc/nonexistent.toml"],
               ["study"], ["study", "x.toml", "--chunk-size", "0"], [], ["nope"], ["--nope"],
               ["compare", "--duration"], ["compare", "extra"], ["compare", "a\nb"]]


class _Simulated(Exception):
    pass


def _refuse(*args, **kwargs):
    raise _Simulated()


@fuzz(60, 600)
def test_hostile_command_lines(data):
    if data.draw(st.booleans(), label="other command"):
        argv = list(data.draw(st.sampled_from(_OTHER_ARGV)))
        argv += data.draw(st.lists(_TOKENS, max_size=2), label="extra")
    else:
        option = data.draw(st.sampled_from(sorted(_REFUSED)), label="option")
        value = data.draw(st.one_of(st.sampled_from(_REFUSED[option]),
                                    st.text(min_size=1, max_size=5).filter(
                                        lambda v: option in ("--road", "--engine", "--damper")
                                        and not v.strip().isalnum())), label="value")
        others = data.draw(st.lists(st.sampled_from(sorted(set(_VALID) - {option})),
                                    unique=True, max_size=3), label="others")
        argv = ["compare", *[w for o in others for w in (o, _VALID[o])], option, value]
    err, out = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as patch:
        for module in (mrcontrol.engine.simulation, mrcontrol.paper.table,
                       mrcontrol.studies.comparison):
            patch.setattr(module, "simulate", _refuse)
        patch.setattr(mrcontrol.studies.run, "run_study", _refuse, raising=False)
        signal.setitimer(signal.ITIMER_REAL, CALL_BUDGET)
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                code = main(argv)
        except SystemExit as stop:
            code = stop.code
        except _Simulated:
            pytest.fail(f"{argv}: a simulation ran")
        except _Hang:
            pytest.fail(f"{argv}: longer than {CALL_BUDGET} s")
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
    text = err.getvalue()
    assert code == 2, (argv, code, text)
    assert text.count("\n") == 1 and text.endswith("\n") and "Traceback" not in text, \
        (argv, text)


# --- the count ------------------------------------------------------------------------

def _counts():
    """``(default, slow)``: the examples the settings of this module's tests configure."""
    default = slow = 0
    for name, test in globals().items():
        inner = getattr(test, "_hypothesis_internal_use_settings", None)
        if not name.startswith("test_") or inner is None:
            continue
        if any(mark.name == "slow" for mark in getattr(test, "pytestmark", [])):
            slow += inner.max_examples
        else:
            default += inner.max_examples
    return default, slow


def test_the_hostile_input_count():
    default, slow = _counts()
    assert default + slow >= LEAST_TOTAL
    assert f"{default + slow:,} generated" in __doc__ and f"{default:,} of them" in __doc__, \
        (default, slow)


# --- conflicting and ignored arguments -------------------------------------------------

_STEP = roads.step(0.01, 0.001)
_CONFLICTS = {
    "car and static_load": lambda: metrics.tyre_load_ratio(
        _RESPONSE, car=mrcontrol.QuarterCarParams(), static_load=3000.0),
    "roads and n": lambda: mrcontrol.simulate_batch(_CAR, [_STEP] * 2, 0.004, n=3,
                                                    engine="numpy"),
    "per-scenario params in a frequency sweep": lambda: analysis.stepped_sine_transmissibility(
        _CAR, [4.0, 8.0], 0.01, params={"plant_m_s": [300.0, 400.0]}, engine="numpy"),
    "speed of a built road": lambda: studies.compare(["passive"], _STEP, 0.05, speed=20.0,
                                                     engine="numpy"),
    "seed of a built road": lambda: studies.compare(["passive"], _STEP, 0.05, seed=3,
                                                    engine="numpy"),
    "step longer than dt": lambda: mrcontrol.simulate(_CAR, _STEP, 0.01, dt=0.001, step=0.002,
                                                      engine="numpy"),
    "solver options on numpy": lambda: mrcontrol.simulate(
        _CAR, _STEP, 0.01, engine="numpy", solve_ivp_kwargs={"rtol": 1e-3}),
    "step on python-control": lambda: mrcontrol.simulate(_CAR, _STEP, 0.01, step=1e-4,
                                                         engine="python-control"),
    "a flag that is not a bool": lambda: mrcontrol.simulate_batch(
        _CAR, [_STEP], 0.004, engine="numpy", return_states=1),
    "nperseg beyond the samples": lambda: analysis.random_road_transmissibility(
        _CAR, [roads.sine_road(0.01, 5.0)], 0.4, engine="numpy", discard=0.1, dt=0.002,
        nperseg=10**6),
    "n_min above n_max": lambda: roads.iso8608_road("C", 20.0, 10.0, n_min=3.0, n_max=2.0),
}
@pytest.mark.parametrize("case", sorted(_CONFLICTS))
def test_conflicting_arguments_are_errors(case):
    with pytest.raises((ValueError, TypeError)):
        _CONFLICTS[case]()


#: Gaps the fuzz found and that are closed: each now a plain error naming its argument.
CLOSED_GAPS = {
    "road_input array": (lambda: mrcontrol.simulate_batch(_CAR, [_STEP], 0.004, engine="numpy",
                                                          road_input=np.zeros(0)),
                         TypeError, "road_input"),
    "engine array": (lambda: mrcontrol.simulate(_CAR, _STEP, 0.004, engine=np.array([1.0, 2.0])),
                     TypeError, "engine"),
    "dt beyond any duration": (lambda: mrcontrol.simulate(_CAR, _STEP, 0.004, engine="numpy",
                                                          dt=1.797693134862316e305),
                               ValueError, "dt"),
    "a time beyond the float range": (lambda: roads.step()(10**400), ValueError, "t must"),
    "solver= on python-control": (lambda: mrcontrol.simulate(_CAR, _STEP, 0.01,
                                                             engine="python-control",
                                                             solver="rk4"),
                                  ValueError, "solver"),
    **{f"metric_gradient return_value={value!r}": (
        lambda value=value: mrcontrol.metric_gradient(_CAR, **{**_GRADIENT,
                                                               "return_value": value}),
        TypeError, "return_value") for value in ("no", math.nan, [0])},
}


@pytest.mark.parametrize("case", sorted(CLOSED_GAPS))
def test_closed_gaps(case):
    call, error, word = CLOSED_GAPS[case]
    with pytest.raises(error, match=word):
        call()

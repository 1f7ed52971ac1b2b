"""Property-based tests (hypothesis): physics, engines, and hostile input to the public API.

Every test is deterministic (``derandomize=True``). The hostile-input tests
call every public callable (of ``PUBLIC``: the root's, the namespaces') that takes arguments,
each with one argument replaced by a generated hostile value (strings,
bools, None, NaN, infinities, negative and huge numbers, huge integers,
nested lists, arrays of wrong shapes and values, objects, callables), and
require: a ``ValueError`` or ``TypeError`` whose message names the argument
(an ``OSError`` for a file path that cannot be opened), or a result without
a silent NaN or infinity; never another exception and never a call longer
than :data:`CALL_BUDGET` seconds. Callables whose valid calls are slow get
hostile values in their first argument only.

The argument checks of :mod:`mrcontrol.blocks.checks` exist to raise: their
valid calls pass the name of the argument they check, and a hostile value
must raise an error naming that name (:data:`ALIASES`). The checks of a
container only (:data:`PASS_THROUGH`) return its items as given: their
result must be of the promised type and may hold a NaN or infinity only
where the hostile argument held one. A block's ``key`` (:class:`BlockInfo`)
is an opaque description compared by ``==``: an infinity in it is valid (a
dropout that never ends), a NaN is refused.
"""

import dataclasses
import inspect
import math
import signal as _signal

import control
import numpy as np
import pytest
import scipy.optimize
from hypothesis import HealthCheck, Phase, assume, given, settings
from hypothesis import strategies as st

import mrcontrol

#: The public names: ``mrcontrol.__all__``, the namespaces' and the modules' checking helpers.
NAMESPACES = (mrcontrol, mrcontrol.config, mrcontrol.blocks, mrcontrol.blocks.checks,
              mrcontrol.model, mrcontrol.roads, mrcontrol.fuzzy, mrcontrol.damper,
              mrcontrol.controllers, mrcontrol.loop, mrcontrol.engine, mrcontrol.metrics,
              mrcontrol.analysis, mrcontrol.studies, mrcontrol.paper)
PUBLIC = {name: getattr(module, name) for module in NAMESPACES for name in module.__all__}

SETTINGS = dict(derandomize=True, deadline=None, database=None,
                suppress_health_check=list(HealthCheck))

#: Hostile examples per public callable, and the least total the suite must run.
HOSTILE_EXAMPLES = 50
HOSTILE_TOTAL = 5000

#: Seconds one hostile call may take before it counts as a hang.
CALL_BUDGET = 3.0


# --- physics ---------------------------------------------------------------------------

_FIELDS = {f.name: f.default for f in dataclasses.fields(mrcontrol.QuarterCarParams)}
CARS = st.builds(lambda factors: mrcontrol.QuarterCarParams(
    **{name: value * factor for (name, value), factor in zip(_FIELDS.items(), factors)}),
    st.lists(st.floats(0.2, 5.0), min_size=len(_FIELDS), max_size=len(_FIELDS)))


@settings(max_examples=60, **SETTINGS)
@given(CARS)
def test_random_cars_are_stable(car):
    poles = np.linalg.eigvals(mrcontrol.passive_statespace(car).A)
    assert poles.size == 6 and np.all(poles.real < 0), poles


BRANCHES = st.one_of(st.sampled_from(["lower", "upper", "positive", "negative"]),
                     st.floats(0.0, 1.0))


@settings(max_examples=150, **SETTINGS)
@given(st.sampled_from(sorted(mrcontrol.damper.COEFFICIENT_SETS)),
       st.sampled_from(mrcontrol.damper.EXTRAPOLATION_POLICIES), st.floats(-1e6, 1e6),
       st.floats(0.0, 2.0), BRANCHES, st.floats(allow_nan=False, allow_infinity=False))
def test_damper_forces_are_finite(coefficients, extrapolation, v, i, branch, any_v):
    damper = mrcontrol.ChoiPolynomialDamper(coefficients, extrapolation=extrapolation)
    assert np.isfinite(damper.force(v, i, branch))        # any piston speed of a car
    low, high = damper.force_range(v, branch)
    assert low <= damper.force(v, i, branch) + 1e-6 * (1 + abs(high))
    try:                                                 # any float: finite or refused
        assert np.isfinite(damper.force(any_v, i, branch))
    except ValueError as error:
        assert "velocity" in str(error)


@settings(max_examples=150, **SETTINGS)
@given(st.floats(-1e7, 1e7), st.floats(-1e3, 1e3), st.floats(0.1, 10.0), BRANCHES,
       st.sampled_from(mrcontrol.damper.EXTRAPOLATION_POLICIES))
def test_inverse_current_stays_within_range(force, v, i_max, branch, extrapolation):
    damper = mrcontrol.ChoiPolynomialDamper(i_max=i_max, extrapolation=extrapolation)
    current, clipped = damper.current_for_force(force, v, branch, return_clipped=True)
    assert 0.0 <= current <= i_max
    if not clipped:                                      # the request is met exactly
        assert damper.force(v, current, branch) == pytest.approx(force, abs=1e-6, rel=1e-9)


_FIS = {method: mrcontrol.paper.paper_fuzzy_system(defuzzification=method)
        for method in mrcontrol.fuzzy.DEFUZZ_METHODS}


@settings(max_examples=150, **SETTINGS)
@given(st.sampled_from(mrcontrol.fuzzy.DEFUZZ_METHODS),
       st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=6),
       st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=6))
def test_fuzzy_outputs_stay_within_the_output_universe(method, xs, ys):
    fis = _FIS[method]
    lo, hi = fis.outputs[0].universe
    n = min(len(xs), len(ys))
    out = np.asarray(fis.evaluate(np.array(xs[:n]), np.array(ys[:n])))
    scalar = fis.evaluate(xs[0], ys[0])
    assert np.all((out >= lo) & (out <= hi)) and lo <= scalar <= hi
    assert scalar == pytest.approx(float(out.ravel()[0]), abs=1e-12)


# --- engines against the reference -----------------------------------------------------

#: States and travels compared sample by sample (the force and current jump
#: where the branch or the command switches, so they are compared by RMS).
_SIGNALS = ["x_p", "x_s", "v_s", "suspension_travel"]


_LOOP = []


@pytest.mark.slow
@settings(max_examples=3, phases=[Phase.explicit, Phase.generate], **SETTINGS)
@given(st.floats(0.6, 1.6), st.floats(0.5, 2.0), st.floats(1000.0, 6000.0),
       st.floats(0.02, 0.1), st.integers(4, 30))
def test_engines_agree_with_python_control(mass, stiffness, c_sky, height, start):
    """Random car, gain and step (0.06 s): numpy and JAX against the adaptive reference."""
    if not _LOOP:                                        # one loop: JAX compiles once
        _LOOP.append(mrcontrol.closed_loop(mrcontrol.skyhook(),
                                           damper=mrcontrol.paper.paper_damper()))
    loop, road = _LOOP[0], mrcontrol.step(height, start * 5e-4)   # on the step grid
    params = {"plant_m_s": 350.0 * mass, "plant_k_s": 60000.0 * stiffness,
              "controller_c_sky": c_sky}
    reference = mrcontrol.simulate(loop, road, 0.06, engine="python-control", params=params,
                                   solve_ivp_kwargs={"rtol": 1e-7, "atol": 1e-10})
    for engine in [e for e in mrcontrol.engine.available_engines() if e != "python-control"]:
        fast = mrcontrol.simulate(loop, road, 0.06, engine=engine, params=params)
        for name in _SIGNALS:
            ref, got = reference.outputs[name], fast.outputs[name]
            scale = np.max(np.abs(ref)) + 1e-12
            assert np.max(np.abs(got - ref)) <= 1e-2 * scale, (engine, name)
        for name in ("a_p", "F_MR"):
            assert mrcontrol.rms(fast, name) == pytest.approx(mrcontrol.rms(reference, name),
                                                              rel=1e-2), (engine, name)


# --- hostile input ---------------------------------------------------------------------

_NUMBERS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, np.float64("nan"), np.float32("inf"),
                     0, 0.0, -0.0, 2**63, np.int64(-5)]),
    st.floats(max_value=-1e-12, allow_nan=False, allow_infinity=False),
    st.integers(max_value=-1),
    st.floats(min_value=1e12, max_value=1.7e308),
    st.integers(min_value=10**12, max_value=10**400),
    st.complex_numbers(max_magnitude=1e300))
_ARRAYS = st.one_of(
    st.builds(np.full, st.lists(st.integers(0, 3), max_size=3).map(tuple),
              st.sampled_from([0.0, math.nan, 1e308, -1.0, math.inf])),
    st.builds(np.array, st.lists(st.text(max_size=2), max_size=3)),
    st.builds(np.bool_, st.booleans()))
_OTHERS = st.one_of(
    st.text(max_size=8), st.binary(max_size=4), st.booleans(), st.none(),
    st.builds(object), st.sampled_from([Ellipsis, type, print.__class__, set(), frozenset()]),
    st.builds(lambda value: (lambda *a, **k: value), st.sampled_from([None, "x", math.nan])),
    st.dictionaries(st.text(max_size=3), st.floats(), max_size=2))
HOSTILE = st.recursive(st.one_of(_NUMBERS, _ARRAYS, _OTHERS),
                       lambda inner: st.lists(inner, max_size=3) | st.tuples(inner, inner),
                       max_leaves=5)

#: Callables whose valid calls simulate or plot: hostile first argument only.
SLOW = {"plot_transmissibility", "loop_blocks", "closed_loop", "mr_quarter_car", "compare",
        "plot_comparison", "plot_improvements", "compare_on_roads", "hysteresis_loop",
        "dissipated_energy", "plot_hysteresis", "tuned_closed_loop", "tune_for_paper",
        "stepped_sine_transmissibility", "random_road_transmissibility",
        "plot_loop_transmissibility", "plot_membership", "plot_surface", "plot_rule_table",
        "metric_gradient", "paper_closed_loop", "paper_table", "paper_table_json",
        "plot_responses", "damper_power", "tune", "write_fis", "study", "run_study",
        "read_study", "study_summary", "study_ranking", "study_improvement",
        "plot_study_boxes", "plot_study_speed", "StudySpec"}

#: Where a message may name the argument differently (or an OSError is right).
ALIASES = {("check_signal_names", "names"): ("outputs",), ("parse_fis", "text"): ("line ",),
           # the checks name the argument their template's ``name`` gives, also where a
           # valid but different range (``low``, ``accepted``...) refuses the value
           **{(check, param): (label,) for check, label in [
               ("real", "c_sky"), ("positive", "c_sky"), ("integer", "count"),
               ("choice", "solver"), ("real_array", "current"), ("block_name", "block"),
               ("at_most", "speed"), ("sequence", "sensors"), ("mapping", "params"),
               ("file_path", "output"), ("flag", "active")]
              for param in ("value", "low", "high", "low_open", "high_open", "accepted",
                            "limit")}}
PATHS = {("read_fis", "path"), ("read_study", "output")}

#: Checks of a container only and result records, and the type of their result (items
#: pass through unchanged).
PASS_THROUGH = {"sequence": list, "mapping": dict, "stack_rows": np.ndarray,
                "StepConvergence": tuple, "OptimalCurrent": mrcontrol.analysis.OptimalCurrent,
                "ActiveBound": mrcontrol.analysis.ActiveBound}

#: Gaps in modules owned elsewhere (see docs/reliability.rst): strict xfail,
#: so the test fails as soon as the fix lands and the entry must go.
KNOWN_GAPS = {
}


def _response(duration=3.0, dt=0.001):
    """A synthetic response with every output of a closed loop (no simulation)."""
    t = np.arange(round(duration / dt) + 1) * dt
    labels = [*mrcontrol.model.OUTPUT_NAMES, "F_MR", "i"]
    k = np.arange(1, len(labels) + 1)[:, None]
    return control.TimeResponseData(t, 0.01 * k * np.sin(2 * np.pi * 0.3 * k * t),
                                    output_labels=labels, issiso=False)


#: Keyword arguments of the valid calls (besides the positional ones of _templates).
_TEMPLATE_KWARGS = {"transmissibility": {"omega": np.array([1.0, 2.0])},
                    "simulate": {"engine": "numpy"}, "simulate_batch": {"engine": "numpy"},
                    "metric_gradient": {"params": {"plant_m_s": 350.0}},
                    "study": {"roads": [{"kind": "paper_step"}]},
                    "test_rig": {"amplitudes": [0.01], "frequencies": [2.0], "currents": [1.0],
                                 "cycles": 1, "sample_rate": 200.0},
                    "make_block": {"inputs": ["u"], "outputs": ["y"], "name": "mine",
                                   "params": {"c": 1.0}}}


def _law(t, x, u, params):
    """A block's output function: ``y = c u``."""
    return params["c"] * u


def _templates():
    """Valid positional arguments of the callables that have required ones."""
    m = mrcontrol
    resp, choi, spencer = _response(), m.damper.choi_coefficients(), m.damper.SPENCER_1997
    fis = m.paper.paper_fuzzy_system()
    structure = fis.structure()
    tri = m.fuzzy.Triangular(-1.0, 0.0, 1.0)
    var, out = (m.fuzzy.LinguisticVariable(n, (-1.0, 1.0), {"Z": tri}) for n in ("e", "u"))
    table = m.metrics.PerformanceTable({"a": {"m": 1.0}, "b": {"m": 2.0}}, baseline="a")
    plant, quick = m.quarter_car(), (m.quarter_car(), m.step(0.01, 0.001), 0.004)
    keys = {k: 1.0 for k in [*m.studies.DEFAULT_WEIGHTS, "rms:suspension_travel",
                             "rms:tyre_force"]}
    return {
        "Mode": (1.0, 1.0, 0.1, "seat", np.ones(3), np.ones(3) / 3, -1 + 1j),
        "simulate": quick, "simulate_batch": quick,
        "LoopBlocks": (plant,), "sensors": (["a_s"],), "controller_kind": (m.skyhook(),),
        **{name: (resp, "a_p") for name in ("apply_weighting", "weighted_rms", "running_rms",
                                            "mtvv", "vdv", "crest_factor", "rms", "peak",
                                            "signal")},
        "comfort_reaction": (0.5,), "Comparison": (table, {"a": resp}, m.step()),
        "make_controller": ("skyhook",), "tuned_controller": ("skyhook",),
        "ChoiCoefficients": (choi.name, choi.b_lower, choi.c_lower, choi.b_upper,
                             choi.c_upper),
        "loop_closure_gap": (choi, 1.0), "point_symmetry_residual": (choi, 1.0),
        "SpencerParameters": tuple(getattr(spencer, f.name)
                                   for f in dataclasses.fields(spencer)),
        "HysteresisLoop": (np.zeros(3),) * 4,
        "Triangular": (-1.0, 0.0, 1.0), "Trapezoidal": (-1.0, 0.0, 0.5, 1.0),
        "Gaussian": (1.0, 0.0), "Gaussian2": (1.0, 0.0, 1.0, 0.5),
        "LinguisticVariable": ("e", (-1.0, 1.0), {"Z": tri}),
        "evenly_spaced_triangles": ("e", (-1.0, 1.0), ["N", "Z", "P"]),
        "Rule": ({"e": "Z"}, {"u": "Z"}), "RuleBase": ([m.fuzzy.Rule({"e": "Z"}, {"u": "Z"})],),
        "MamdaniSystem": ([var], [out], [m.fuzzy.Rule({"e": "Z"}, {"u": "Z"})]),
        "SystemStructure": tuple(getattr(structure, f.name)
                                 for f in dataclasses.fields(structure)),
        "defuzzify": (np.linspace(0, 1, 5), np.ones(5)),
        "read_fis": ("missing.fis",), "parse_fis": (m.fuzzy.format_fis(fis),),
        "format_fis": (fis,),
        "TracedResponse": (np.zeros(3), {"a": np.zeros(3)}),
        "iso8608_psd": ("C", 0.1), "iso8608_road": ("C", 20.0, 10.0),
        "measured_road": ([0.0, 1.0, 2.0], [0.0, 0.01, 0.0], 10.0),
        "paper_metrics": (resp,), "improvement_percent": (1.0, 2.0),
        "rms_reduction": (np.ones(3),), "peak_reduction": (np.ones(3),),
        "PerformanceTable": ({"a": {"m": 1.0}},),
        "plant_dynamics": (np.zeros(6), np.zeros(2), m.QuarterCarParams()),
        "plant_outputs": (np.zeros(6), np.zeros(2), m.QuarterCarParams()),
        "Metric": ("m", m.rms, "l", "u"), "register_metric": ("fuzzed", m.rms),
        "get_metric": ("rms:a_p",), "evaluate_metric": (resp, "rms:a_p"),
        "ButcherTableau": ("midpoint", 2, ((), (0.5,)), (0.0, 1.0), (0.0, 0.5)),
        "evaluate_metrics": (resp, ["rms:a_p"]), "tyre_load_ratio": (resp,),
        "tyre_off_ground_time": (resp,), "check_road": (m.step(),),
        "check_signal_names": (["a_p"], ["a_p", "x_p"], "outputs"),
        "TuningResult": ({"a": 1.0}, {"a": 1.0}, 1.0, {"a": 1.0},
                         scipy.optimize.OptimizeResult()),
        "tuning_objective": (resp, keys),
        "ParameterKeys": ("mine", {"c": 1.0}), "make_block": (None, _law),
        "renamed": (m.blocks.make_block(None, _law, inputs=["u"], outputs=["y"], name="mine",
                                        params={"c": 1.0}), "other"),
        "stack_rows": ([1.0, np.zeros(2)],),
        "real": (1.0, "c_sky"), "positive": (1.0, "c_sky"), "integer": (1, "count"),
        "choice": ("rk4", "solver", ("rk4", "heun")), "real_array": ([1.0], "current"),
        "block_name": ("plant", "block"), "at_most": (1.0, 10.0, "speed"),
        "sequence": ([1.0], "sensors"), "mapping": ({"a": 1.0}, "params"),
        "file_path": ("out.csv", "output"), "flag": (True, "active"),
        "RoadKind": (m.step, False, False), "test_rig": (m.damper.TanhDamper(),),
    }


def _cases():
    """``(name, parameter names to replace, args, kwargs)`` for every public callable."""
    cases = []
    for name, obj in PUBLIC.items():
        if not callable(obj) or isinstance(obj, dict):
            continue
        try:
            params = [p for p in inspect.signature(obj).parameters.values()
                      if p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
        except (TypeError, ValueError):
            continue
        if params:
            cases.append((name, params))
    return cases


CASES = _cases()
_TEMPLATES = {}


def _call_spec(name, params):
    """The valid call of ``name`` and the parameters hostile values may replace."""
    if not _TEMPLATES:
        _TEMPLATES.update(_templates())
    template = _TEMPLATES.get(name)
    required = [p for p in params if p.default is p.empty and p.kind != p.KEYWORD_ONLY]
    if name in SLOW or (template is None and required):
        # First argument only; other required ones are hostile too (any may be named).
        return None, [params[0]], required
    return (template or (), _TEMPLATE_KWARGS.get(name, {})), params, required


class _Hang(Exception):
    pass


def _alarm(*_):
    raise _Hang()


def _nonfinite(obj, depth=0):
    """A description of a NaN or infinity inside a result, or ``None``."""
    if depth > 4 or obj is None or isinstance(obj, (bool, np.bool_, str, bytes, int)):
        return None
    if isinstance(obj, (float, complex, np.number)):
        return None if np.isfinite(obj) else repr(obj)
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc" and not np.all(np.isfinite(obj)):
            return "array"
        return next(filter(None, (_nonfinite(v, depth + 1) for v in obj.ravel()[:50])), None) \
            if obj.dtype == object else None
    if isinstance(obj, (list, tuple, set, frozenset)):
        return next(filter(None, (_nonfinite(v, depth + 1) for v in list(obj)[:50])), None)
    if isinstance(obj, dict):
        return next(filter(None, (_nonfinite(v, depth + 1) for v in list(obj.values())[:50])),
                    None)
    if isinstance(obj, mrcontrol.Road):
        try:
            heights = np.asarray(obj(np.linspace(0.0, 5.0, 11)), dtype=float)
        except ValueError:           # a wrapped callable that refuses: not silent
            return None
        return "road heights" if not np.all(np.isfinite(heights)) else \
            _nonfinite(tuple(obj.breakpoints), depth + 1)
    if isinstance(obj, control.InputOutputSystem):
        return _nonfinite(dict(getattr(obj, "params", None) or {}), depth + 1)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        fields = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        if isinstance(obj, mrcontrol.blocks.BlockInfo):
            fields.pop("key")    # opaque, compared by ==: infinities valid, NaN refused
        return _nonfinite(fields, depth + 1)
    return None


def _same(a, b):
    try:
        return a is b or (type(a) is type(b) and bool(a == b))
    except Exception:                # arrays and other values without a plain ==
        return False


def _check_call(function, name, args, kwargs, replaced, sent=None):
    """Call once; the outcome must be a named ValueError/TypeError or a finite result.

    ``sent``: the hostile values, of which a check in :data:`PASS_THROUGH` may
    return non-finite items.
    """
    before = dict(mrcontrol.METRICS)
    _signal.setitimer(_signal.ITIMER_REAL, CALL_BUDGET)
    try:
        result = function(*args, **kwargs)
    except (ValueError, TypeError) as error:
        message = str(error)
        words = [p.name for p in replaced]
        words += [w for p in replaced for w in ALIASES.get((name, p.name), ())]
        assert any(w in message for w in words), (
            f"{name}: {type(error).__name__} does not name {words}: {message}")
        return
    except OSError:
        assert any((name, p.name) in PATHS for p in replaced), f"{name}: OSError"
        return
    except _Hang:
        pytest.fail(f"{name} ran longer than {CALL_BUDGET} s")
    except Exception as error:       # anything else is a failure of the boundary
        pytest.fail(f"{name} raised {type(error).__name__}: {error}")
    finally:
        _signal.setitimer(_signal.ITIMER_REAL, 0)
        mrcontrol.METRICS.clear()
        mrcontrol.METRICS.update(before)
    bad = _nonfinite(result)
    if name in PASS_THROUGH:
        assert isinstance(result, PASS_THROUGH[name]), f"{name} answered with {result!r}"
        assert bad is None or _nonfinite(sent) is not None, \
            f"{name} answered a hostile argument with {bad} it did not hold"
        return
    assert bad is None, f"{name} answered a hostile argument with {bad}"


@pytest.mark.parametrize("name, params", CASES, ids=[c[0] for c in CASES])
def test_hostile_arguments_raise_plain_errors(name, params, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)                  # a path that opens finds nothing
    template, replaceable, required = _call_spec(name, params)
    function, calls = PUBLIC[name], []
    previous = _signal.signal(_signal.SIGALRM, _alarm)

    @settings(max_examples=HOSTILE_EXAMPLES, phases=[Phase.explicit, Phase.generate],
              **SETTINGS)
    @given(st.data())
    def run(data):
        param = data.draw(st.sampled_from(replaceable), label="argument")
        value = data.draw(HOSTILE, label="value")
        assume(param.default is param.empty or not _same(value, param.default))
        if name in SLOW:
            assume(value is not None)            # None is a default that would simulate
        if template is None:
            others = [data.draw(HOSTILE) for _ in required[1:]]
            args, kwargs = [value, *others], dict(_TEMPLATE_KWARGS.get(name, {}))
            sent = [value, *others]
            replaced = required or [param]
            if not required:
                args, kwargs = [], {**kwargs, param.name: value}
        else:
            args, kwargs = list(template[0]), dict(template[1])
            index = params.index(param)
            if param.kind == param.KEYWORD_ONLY or index >= len(args):
                kwargs[param.name] = value
            else:
                args[index] = value
            replaced, sent = [param], value
        calls.append(name)
        _check_call(function, name, args, kwargs, replaced, sent)

    try:
        if name in KNOWN_GAPS:                   # fails once the gap is fixed
            with pytest.raises((AssertionError, pytest.fail.Exception)):
                run()
            pytest.xfail(KNOWN_GAPS[name])
        run()
    finally:
        _signal.signal(_signal.SIGALRM, previous)
    assert len(calls) >= HOSTILE_EXAMPLES


def test_hostile_input_budget():
    """The suite sends at least HOSTILE_TOTAL hostile inputs to callables without gaps."""
    checked = [name for name, _ in CASES if name not in KNOWN_GAPS]
    assert len(checked) * HOSTILE_EXAMPLES >= HOSTILE_TOTAL, len(checked)
    assert set(KNOWN_GAPS) <= {name for name, _ in CASES}    # no stale entry

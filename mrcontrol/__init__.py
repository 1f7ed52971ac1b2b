"""mrcontrol: semi-active vehicle suspensions with MR dampers, on python-control.

Every block is a :class:`control.NonlinearIOSystem` with named signals; see
the documentation for the model, the damper, the controllers and the
reproduction of the source paper.

Namespaces (see the docs, "Architecture"): the root exports the modelling
API -- the plant, dampers, controllers and the other blocks, the closed
loop, simulation, roads, metrics, analysis, comparison, tuning and studies.
Specialist subpackages stay namespaced, as ``skfuzzy.control`` and
python-control's ``optimal`` and ``flatsys`` do: :mod:`mrcontrol.fuzzy`
(the Mamdani toolkit), :mod:`mrcontrol.damper` (coefficient sets, branch
mechanism, hysteresis figures besides the models and blocks exported
here), :mod:`mrcontrol.paper` (everything about the source paper, a few
entry points of which the root re-exports) and :mod:`mrcontrol.faults`.
"""

from . import controllers, damper, engine, faults, fuzzy, paper  # noqa: F401  (namespaces)
from .analysis import (
    DEFAULT_TRANSMISSIBILITY_OUTPUTS,
    Mode,
    passive_modes,
    plot_transmissibility,
    transmissibility,
    undamped_natural_frequencies,
)
from .batch import simulate_batch
from .closedloop import (
    DEFAULT_SENSOR_BANDWIDTH,
    LoopBlocks,
    closed_loop,
    controller_kind,
    loop_blocks,
    mr_quarter_car,
    sensors,
)
from .comfort import ISO2631_PARAMETERS, apply_weighting, iso2631_weighting
from .comfort_measures import (
    COMFORT_REACTIONS,
    comfort_reaction,
    crest_factor,
    mtvv,
    running_rms,
    vdv,
    weighted_rms,
)
from .comparison import (
    ROAD_METRICS,
    Comparison,
    compare,
    compare_on_roads,
    plot_comparison,
    plot_improvements,
)
from .controllers import *  # noqa: F403  (every controller is modelling API)
from .damper.blocks import bouc_wen_damper, current_driver, damper_inverse, mr_damper
from .damper.boucwen import SpencerBoucWen
from .damper.choi import ChoiPolynomialDamper
from .damper.model import DamperModel
from .engine.backends import ENGINES, available_engines
from .frequency import (
    plot_loop_transmissibility,
    random_road_transmissibility,
    stepped_sine_transmissibility,
)
from .gradient import TracedResponse, metric_gradient
from .iso8608 import ISO8608_CLASSES, ISO8608_N0, iso8608_psd, iso8608_road, measured_road
from .metrics import (
    COMPARISON_METRICS,
    PerformanceTable,
    improvement_percent,
    peak,
    response_metrics,
    rms,
    signal,
)
from .paper.controller import fuzzy_controller
from .paper.scenario import (
    PAPER_DT,
    PAPER_DURATION,
    paper_bump,
    paper_closed_loop,
    paper_damper,
    paper_step,
)
from .params import GRAVITY, QuarterCarParams
from .plant import TYRE_MODELS, passive_statespace, plant_dynamics, plant_outputs, quarter_car
from .plotting import controller_color, plot_responses
from .registry import (
    METRICS,
    Metric,
    evaluate_metric,
    evaluate_metrics,
    get_metric,
    register_metric,
)
from .roadholding import damper_power, static_tyre_load, tyre_load_ratio, tyre_off_ground_time
from .roads import Road, bump, bump_train, chirp_road, pothole, sine_road, step
from .safety import DEFAULT_GRACE_TIME, DEFAULT_SAFE_CURRENT, failsafe
from .sampling import sample_time, sampled, sampled_blocks
from .signals import (
    FILTERED_SIGNALS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    SENSOR_SIGNALS,
    SIGNAL_DESCRIPTIONS,
    STATE_NAMES,
)
from .simulation import DEFAULT_SOLVER_OPTIONS, DEFAULT_STEP, simulate
from .studies import read_study, run_study, study
from .study_results import (
    plot_study_boxes,
    plot_study_speed,
    study_improvement,
    study_ranking,
    study_summary,
)
from .study_spec import StudySpec
from .tuning import DEFAULT_WEIGHTS, TUNING_METHODS, TuningResult, tune, tuning_objective

__version__ = "0.1.0"

__all__ = [
    # plant, parameters and the signal vocabulary
    "QuarterCarParams", "GRAVITY", "TYRE_MODELS", "quarter_car", "plant_dynamics",
    "plant_outputs", "passive_statespace", "STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES",
    "SENSOR_SIGNALS", "FILTERED_SIGNALS", "SIGNAL_DESCRIPTIONS",
    # damper models and blocks (the rest of the damper is in mrcontrol.damper)
    "DamperModel", "ChoiPolynomialDamper", "SpencerBoucWen", "mr_damper", "current_driver",
    "damper_inverse", "bouc_wen_damper",
    # controllers (all of mrcontrol.controllers, and the paper's fuzzy controller)
    "constant_current", "skyhook_on_off", "skyhook", "groundhook",  # noqa: F405
    "hybrid_skyhook_groundhook", "add_controller", "sh_add", "SH_ADD_STEP",  # noqa: F405
    "ON_OFF_STEP", "DYKE_STEP", "pid_controller", "lqr_gains", "lqr_controller",  # noqa: F405
    "LQR_STATE_SIGNALS", "CONTROLLERS", "make_controller", "fuzzy_controller",  # noqa: F405
    # the loop, sampled ECU blocks, the fail-safe supervisor
    "DEFAULT_SENSOR_BANDWIDTH", "LoopBlocks", "sensors", "loop_blocks", "closed_loop",
    "controller_kind", "mr_quarter_car", "sampled", "sample_time", "sampled_blocks",
    "failsafe", "DEFAULT_GRACE_TIME", "DEFAULT_SAFE_CURRENT",
    # simulation
    "simulate", "simulate_batch", "DEFAULT_SOLVER_OPTIONS", "DEFAULT_STEP", "ENGINES",
    "available_engines", "metric_gradient", "TracedResponse",
    # roads
    "Road", "step", "bump", "bump_train", "pothole", "sine_road", "chirp_road",
    "ISO8608_CLASSES", "ISO8608_N0", "iso8608_psd", "iso8608_road", "measured_road",
    # metrics, the metric registry, comfort and road holding
    "COMPARISON_METRICS", "response_metrics", "rms", "peak", "signal", "improvement_percent",
    "PerformanceTable", "Metric", "METRICS", "register_metric", "get_metric",
    "evaluate_metric", "evaluate_metrics", "ISO2631_PARAMETERS", "iso2631_weighting",
    "apply_weighting", "weighted_rms", "running_rms", "mtvv", "vdv", "crest_factor",
    "COMFORT_REACTIONS", "comfort_reaction", "static_tyre_load", "tyre_load_ratio",
    "tyre_off_ground_time", "damper_power",
    # analysis and frequency response
    "Mode", "passive_modes", "undamped_natural_frequencies", "transmissibility",
    "plot_transmissibility", "DEFAULT_TRANSMISSIBILITY_OUTPUTS",
    "stepped_sine_transmissibility", "random_road_transmissibility",
    "plot_loop_transmissibility",
    # comparison, tuning and studies
    "Comparison", "compare", "compare_on_roads", "plot_comparison", "plot_improvements",
    "ROAD_METRICS", "TuningResult", "tuning_objective", "tune", "DEFAULT_WEIGHTS",
    "TUNING_METHODS", "study", "run_study", "read_study", "StudySpec", "study_summary",
    "study_ranking", "study_improvement", "plot_study_boxes", "plot_study_speed",
    # plots
    "plot_responses", "controller_color",
    # the source paper's scenario, re-exported from mrcontrol.paper
    "PAPER_DURATION", "PAPER_DT", "paper_step", "paper_bump", "paper_damper",
    "paper_closed_loop",
]

#: Documented names that left the root: name -> the namespace that holds it now.
_MOVED = {
    **dict.fromkeys([
        "MembershipFunction", "Triangular", "Trapezoidal", "Gaussian", "Gaussian2",
        "LinguisticVariable", "evenly_spaced_triangles", "Rule", "RuleBase", "MamdaniSystem",
        "SystemStructure", "DEFUZZ_METHODS", "defuzzify", "read_fis", "write_fis",
        "parse_fis", "format_fis", "plot_membership", "plot_surface", "plot_rule_table",
    ], "mrcontrol.fuzzy"),
    **dict.fromkeys([
        "ChoiCoefficients", "COEFFICIENT_SETS", "DEFAULT_COEFFICIENT_SET", "FIT_VELOCITY",
        "choi_coefficients", "loop_closure_gap", "point_symmetry_residual",
        "EXTRAPOLATION_POLICIES", "loop_branch", "AccelerationBranch", "BranchedDamper",
        "SpencerParameters", "SPENCER_1997", "BOUC_WEN_SOLVER_SETTINGS", "HysteresisLoop",
        "hysteresis_loop", "dissipated_energy", "plot_hysteresis",
    ], "mrcontrol.damper"),
    **dict.fromkeys([
        "PAPER_INPUT_LABELS", "PAPER_OUTPUT_LABELS", "PAPER_RULE_TABLE", "paper_fuzzy_system",
        "paper_controller", "PAPER_TABLE3", "PAPER_METRICS", "paper_metrics", "paper_table",
        "paper_table_json", "TUNING_SETUPS", "TUNED_DESIGNS", "tuned_controller",
        "tuned_closed_loop", "tune_for_paper",
    ], "mrcontrol.paper"),
    "check_road": "mrcontrol.roads",
    "check_signal_names": "mrcontrol.signals",
}


def __getattr__(name):
    if name == "designs":                    # the deprecated module, which warns
        from . import designs

        return designs
    from ._deprecation import moved_attribute

    return moved_attribute(__name__, _MOVED, name)

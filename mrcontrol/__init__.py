"""mrcontrol: semi-active vehicle suspensions with MR dampers, on python-control.

Every block is a :class:`control.NonlinearIOSystem` with named signals. The
root exports the names a model is built, simulated and judged with day to
day; everything else lives in the subpackage of its layer (see the docs,
"Architecture"), from the bottom up:

:mod:`mrcontrol.blocks` (how a block is written), :mod:`mrcontrol.model`
(the quarter car, its parameters and signals), :mod:`mrcontrol.roads`,
:mod:`mrcontrol.fuzzy` (the Mamdani toolkit), :mod:`mrcontrol.damper`,
:mod:`mrcontrol.controllers`, :mod:`mrcontrol.loop` (the wired loop, faults,
fail-safe), :mod:`mrcontrol.engine` (simulation), :mod:`mrcontrol.metrics`,
:mod:`mrcontrol.analysis`, :mod:`mrcontrol.studies` (comparison, tuning,
studies), :mod:`mrcontrol.paper` (the source paper) and
:mod:`mrcontrol.config` (defaults).
"""

from . import (  # noqa: F401  (the subpackages, as namespaces)
    analysis,
    blocks,
    config,
    controllers,
    damper,
    engine,
    fuzzy,
    loop,
    metrics,
    model,
    paper,
    roads,
    studies,
)
from .analysis import (
    metric_gradient,
    optimal_current,
    passive_modes,
    plot_responses,
    plot_transmissibility,
    random_road_transmissibility,
    stepped_sine_transmissibility,
    transmissibility,
)
from .blocks import sampled
from .controllers import (
    CONTROLLERS,
    add_controller,
    constant_current,
    fuzzy_controller,
    groundhook,
    hybrid_skyhook_groundhook,
    lqr_controller,
    make_controller,
    pid_controller,
    sh_add,
    skyhook,
)
from .damper import ChoiPolynomialDamper, SpencerBoucWen
from .engine import simulate, simulate_batch
from .loop import closed_loop, failsafe, mr_quarter_car
from .metrics import (
    METRICS,
    crest_factor,
    evaluate_metric,
    evaluate_metrics,
    mtvv,
    peak,
    register_metric,
    rms,
    tyre_load_ratio,
    vdv,
    weighted_rms,
)
from .model import QuarterCarParams, passive_statespace, quarter_car
from .paper import paper_bump, paper_closed_loop, paper_step
from .roads import (
    Road,
    bump,
    chirp_road,
    iso8608_road,
    measured_road,
    pothole,
    sine_road,
    step,
)
from .studies import (
    StudySpec,
    compare,
    compare_on_roads,
    controller_gap,
    read_study,
    study,
    study_summary,
    tune,
)

__version__ = "0.1.0"

__all__ = [
    # the model and its dampers
    "quarter_car", "QuarterCarParams", "passive_statespace", "ChoiPolynomialDamper",
    "SpencerBoucWen",
    # controllers
    "CONTROLLERS", "make_controller", "constant_current", "skyhook", "groundhook",
    "hybrid_skyhook_groundhook", "add_controller", "sh_add", "pid_controller",
    "lqr_controller", "fuzzy_controller",
    # the loop
    "closed_loop", "mr_quarter_car", "failsafe", "sampled",
    # roads
    "Road", "step", "bump", "pothole", "sine_road", "chirp_road", "iso8608_road",
    "measured_road",
    # simulation
    "simulate", "simulate_batch",
    # metrics
    "rms", "peak", "METRICS", "evaluate_metric", "evaluate_metrics",
    "register_metric", "weighted_rms", "vdv", "mtvv", "crest_factor", "tyre_load_ratio",
    # analysis
    "passive_modes", "transmissibility", "plot_transmissibility",
    "stepped_sine_transmissibility", "random_road_transmissibility", "metric_gradient",
    "optimal_current", "plot_responses",
    # comparison, tuning and studies
    "compare", "compare_on_roads", "controller_gap", "tune", "study", "read_study", "StudySpec",
    "study_summary",
    # the source paper's scenario
    "paper_step", "paper_bump", "paper_closed_loop",
]

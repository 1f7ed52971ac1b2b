"""Studies: comparison, tuning, and sweeps of controller x road x speed x parameter x seed.

:mod:`.comparison` (:func:`compare`, :func:`compare_on_roads`), :mod:`.gap`
(:func:`controller_gap`, each controller against the semi-active optimum),
:mod:`.tuning` (:func:`tune`), :mod:`.run` (:func:`study`, in-process or on
dask), :mod:`.spec` (:class:`StudySpec`, plain data and TOML),
:mod:`.plan`, :mod:`.builders`, :mod:`.parts` (how a spec becomes chunks of
simulations), :mod:`.store` (the output folder) and :mod:`.results`
(summaries of a study's table) and :mod:`.result_plots` (its plots).
"""

from . import (  # noqa: F401
    builders,
    comparison,
    comparison_plots,
    gap,
    result_plots,
    results,
    run,
    spec,
    tuning,
)
from .builders import RoadKind, register_damper_kind, register_road_kind
from .comparison import *  # noqa: F403
from .comparison_plots import *  # noqa: F403
from .gap import *  # noqa: F403
from .result_plots import *  # noqa: F403
from .results import *  # noqa: F403
from .run import *  # noqa: F403
from .spec import *  # noqa: F403
from .tuning import *  # noqa: F403

__all__ = [*comparison.__all__, *comparison_plots.__all__, *gap.__all__, *tuning.__all__,
           *run.__all__, *spec.__all__, *results.__all__, *result_plots.__all__, "RoadKind",
           "register_road_kind", "register_damper_kind"]

"""mrcontrol: semi-active vehicle suspensions with MR dampers, on python-control.

Every block is a :class:`control.NonlinearIOSystem` with named signals; see
the documentation for the model, the damper, the controllers and the
reproduction of the source paper.
"""

from . import (  # noqa: F401  (subpackages such as faults stay namespaced)
    analysis,
    batch,
    closedloop,
    comfort,
    comfort_measures,
    comparison,
    controllers,
    damper,
    designs,
    engine,
    faults,
    frequency,
    fuzzy,
    gradient,
    iso8608,
    metrics,
    paper,
    params,
    plant,
    plotting,
    registry,
    roadholding,
    roads,
    safety,
    sampling,
    signals,
    simulation,
    studies,
    study_results,
    study_spec,
    tuning,
)
from .analysis import *  # noqa: F403
from .batch import *  # noqa: F403
from .closedloop import *  # noqa: F403
from .comfort import *  # noqa: F403
from .comfort_measures import *  # noqa: F403
from .comparison import *  # noqa: F403
from .controllers import *  # noqa: F403
from .damper import *  # noqa: F403
from .designs import *  # noqa: F403
from .engine import ENGINES, available_engines
from .frequency import *  # noqa: F403
from .fuzzy import *  # noqa: F403
from .gradient import *  # noqa: F403
from .iso8608 import *  # noqa: F403
from .metrics import *  # noqa: F403
from .paper import *  # noqa: F403
from .params import *  # noqa: F403
from .plant import *  # noqa: F403
from .plotting import *  # noqa: F403
from .registry import *  # noqa: F403
from .roadholding import *  # noqa: F403
from .roads import *  # noqa: F403
from .safety import *  # noqa: F403
from .sampling import *  # noqa: F403
from .signals import *  # noqa: F403
from .simulation import *  # noqa: F403
from .studies import *  # noqa: F403
from .study_results import *  # noqa: F403
from .study_spec import *  # noqa: F403
from .tuning import *  # noqa: F403

__version__ = "0.1.0"

__all__ = [
    *analysis.__all__,
    *batch.__all__,
    *closedloop.__all__,
    *comfort.__all__,
    *comfort_measures.__all__,
    *comparison.__all__,
    *controllers.__all__,
    *damper.__all__,
    *designs.__all__,
    "ENGINES",
    "available_engines",
    *frequency.__all__,
    *fuzzy.__all__,
    *gradient.__all__,
    *iso8608.__all__,
    *metrics.__all__,
    *paper.__all__,
    *params.__all__,
    *plant.__all__,
    *plotting.__all__,
    *registry.__all__,
    *roadholding.__all__,
    *roads.__all__,
    *safety.__all__,
    *signals.__all__,
    *simulation.__all__,
    *studies.__all__,
    *study_results.__all__,
    *study_spec.__all__,
    *tuning.__all__,
]

"""mrcontrol: semi-active vehicle suspensions with MR dampers, on python-control.

Every block is a :class:`control.NonlinearIOSystem` with named signals; see
the documentation for the model, the damper, the controllers and the
reproduction of the source paper.
"""

from . import (
    analysis,
    batch,
    closedloop,
    comparison,
    controllers,
    damper,
    designs,
    fuzzy,
    metrics,
    paper,
    params,
    plant,
    plotting,
    roads,
    simulation,
    tuning,
)
from .analysis import *  # noqa: F403
from .batch import *  # noqa: F403
from .closedloop import *  # noqa: F403
from .comparison import *  # noqa: F403
from .controllers import *  # noqa: F403
from .damper import *  # noqa: F403
from .designs import *  # noqa: F403
from .fuzzy import *  # noqa: F403
from .metrics import *  # noqa: F403
from .paper import *  # noqa: F403
from .params import *  # noqa: F403
from .plant import *  # noqa: F403
from .plotting import *  # noqa: F403
from .roads import *  # noqa: F403
from .simulation import *  # noqa: F403
from .tuning import *  # noqa: F403

__version__ = "0.1.0"

__all__ = [
    *analysis.__all__,
    *batch.__all__,
    *closedloop.__all__,
    *comparison.__all__,
    *controllers.__all__,
    *damper.__all__,
    *designs.__all__,
    *fuzzy.__all__,
    *metrics.__all__,
    *paper.__all__,
    *params.__all__,
    *plant.__all__,
    *plotting.__all__,
    *roads.__all__,
    *simulation.__all__,
    *tuning.__all__,
]

"""MR-damper models and python-control blocks.

Choi polynomial model (paper eqs. 1-4) with inverse and out-of-range policy,
the filtered-acceleration branch mechanism, Spencer's modified Bouc-Wen
model, the damper / driver / inverse blocks, the quarter car with a damper,
and hysteresis figures.
"""

from .blocks import current_driver, damper_inverse, mr_damper
from .boucwen import (
    BOUC_WEN_SOLVER_SETTINGS,
    SPENCER_1997,
    SpencerBoucWen,
    SpencerParameters,
    bouc_wen_damper,
)
from .branch import AccelerationBranch
from .car import mr_quarter_car
from .choi import (
    COEFFICIENT_SETS,
    DEFAULT_COEFFICIENT_SET,
    EXTRAPOLATION_POLICIES,
    FIT_VELOCITY,
    ChoiCoefficients,
    ChoiPolynomialDamper,
    choi_coefficients,
    loop_closure_gap,
    point_symmetry_residual,
)
from .plotting import HysteresisLoop, dissipated_energy, hysteresis_loop, plot_hysteresis

__all__ = [
    "ChoiCoefficients",
    "COEFFICIENT_SETS",
    "DEFAULT_COEFFICIENT_SET",
    "FIT_VELOCITY",
    "EXTRAPOLATION_POLICIES",
    "choi_coefficients",
    "loop_closure_gap",
    "point_symmetry_residual",
    "ChoiPolynomialDamper",
    "AccelerationBranch",
    "mr_damper",
    "current_driver",
    "damper_inverse",
    "SpencerParameters",
    "SPENCER_1997",
    "BOUC_WEN_SOLVER_SETTINGS",
    "SpencerBoucWen",
    "bouc_wen_damper",
    "mr_quarter_car",
    "HysteresisLoop",
    "hysteresis_loop",
    "dissipated_energy",
    "plot_hysteresis",
]

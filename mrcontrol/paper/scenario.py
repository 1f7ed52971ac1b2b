"""The source paper's scenario: its step, a bump, its damper and its semi-active car.

The paper does not state its step. A step of 0.1 m at t = 0.5 s, simulated
from rest for 4 s and sampled every 1 ms, reproduces the printed passive
column to about four significant figures (see the docs, "Reproducing the
paper"). The bump of its Fig. 5 is not specified either; :func:`paper_bump`
is a documented choice, not a reproduction.

The semi-active column needs the design choices the paper leaves open; the
ones fixed here are in :func:`paper_damper` and
:func:`mrcontrol.paper.paper_controller`.
"""

from __future__ import annotations

from ..controllers.paper_fuzzy import paper_controller
from ..damper.choi import ChoiPolynomialDamper
from ..loop.closedloop import closed_loop
from ..roads.profiles import bump, step
from ..studies.builders import RoadKind, register_damper_kind, register_road_kind

__all__ = ["PAPER_DURATION", "PAPER_DT", "paper_step", "paper_bump", "paper_damper",
           "paper_closed_loop"]

#: Simulated time (s) and output sample period (s) of the paper's scenario.
PAPER_DURATION = 4.0
PAPER_DT = 1e-3


def paper_step():
    """The step road that reproduces the paper's Table 3: 0.1 m at t = 0.5 s.

    Returns
    -------
    Road
    """
    return step(0.1, 0.5)


def paper_bump():
    """A haversine bump for the paper's Fig. 5 equivalent (our choice).

    0.1 m high and 2 m long, crossed at 10 m/s from t = 0.5 s (0.2 s long);
    the paper gives no figures for its bump.

    Returns
    -------
    Road
    """
    return bump(height=0.1, length=2.0, speed=10.0, t0=0.5)


def paper_damper():
    """The MR damper of the paper's semi-active car, with the choices it leaves open.

    Choi polynomial with the corrected Table 1 (the printed ``b_4`` of the
    upper curve has lost its sign, see :func:`mrcontrol.damper.loop_closure_gap`),
    ``i_max = 2 A``, and ``extrapolation="hold"``: beyond the fitted
    +/-157 mm/s the force stays at its boundary value. The paper's step
    drives the piston at several m/s, where the raw polynomial diverges; of
    the policies of :class:`mrcontrol.ChoiPolynomialDamper`, holding the
    boundary force is the one that reproduces its Table 3 (the viscous
    continuation adds about 1.6 kN s/m at every current, which lands 6-9
    points short of the printed improvements).

    Returns
    -------
    ChoiPolynomialDamper
    """
    return ChoiPolynomialDamper("corrected", i_max=2.0, extrapolation="hold")


def paper_closed_loop(controller=None, **loop_options):
    """The paper's semi-active car: plant, fuzzy controller, inverse model, damper.

    Parameters
    ----------
    controller : control.NonlinearIOSystem, optional
        Controller block; :func:`mrcontrol.paper.paper_controller` by default.
    **loop_options
        Passed to :func:`mrcontrol.closed_loop`.

    Returns
    -------
    control.InterconnectedSystem
    """
    loop_options.setdefault("damper", paper_damper())
    return closed_loop(paper_controller() if controller is None else controller,
                       **loop_options)


def _paper_road(make):
    def build(speed, seed):
        return make()
    return build


# studies name the paper's roads and damper: {"kind": "paper_step"}, damper="paper"
register_road_kind("paper_step", RoadKind(_paper_road(paper_step), False, False))
register_road_kind("paper_bump", RoadKind(_paper_road(paper_bump), False, False))
register_damper_kind("paper", paper_damper)

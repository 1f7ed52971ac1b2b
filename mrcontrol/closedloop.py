"""The semi-active closed loop, wired in one place.

The data path of a semi-active quarter car::

    road x_r --> plant --> sensors --> controller --(F_desired)--> inverse model
                   ^                       |                          |
                   |                       +-------(i_cmd)------------+
                   |                                                  v
                   +------ F_MR <------ damper <------ i <------ current driver

:func:`loop_blocks` builds the blocks and :func:`closed_loop` wires them with
:func:`control.interconnect` by explicit connections, so that every link
above is one line of :meth:`LoopBlocks.connections`. Both
:func:`closed_loop` and the batched simulator (:mod:`mrcontrol.batch`) use
the same blocks and the same wiring.

Controllers read measured signals by name. Signals without direct
feedthrough from the damper force (displacements, velocities, travels, tyre
force) go straight from the plant to the controller; signals with it
(accelerations and the damper force itself) go through a first-order sensor
filter (an accelerometer or load cell with a finite bandwidth), which is also
what keeps the loop free of algebraic loops.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import control
import numpy as np

from .damper import (
    AccelerationBranch,
    ChoiPolynomialDamper,
    current_driver,
    damper_inverse,
    mr_damper,
)
from .plant import OUTPUT_NAMES, _resolve_params, quarter_car

__all__ = [
    "SENSOR_SIGNALS",
    "FILTERED_SIGNALS",
    "LoopBlocks",
    "sensors",
    "loop_blocks",
    "closed_loop",
    "controller_kind",
    "loop_branch",
]

#: Signals a controller may read: every plant output and the damper force.
SENSOR_SIGNALS = (*OUTPUT_NAMES, "F_MR")

#: Signals measured through a first-order sensor filter (they have direct
#: feedthrough from the damper force, so reading them unfiltered would make
#: an algebraic loop).
FILTERED_SIGNALS = ("a_p", "a_s", "a_us", "a_rel", "F_MR")

#: Default sensor bandwidth (Hz) of the filtered signals.
DEFAULT_SENSOR_BANDWIDTH = 100.0


def _bandwidth(value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"sensor_bandwidth must be a finite frequency > 0 Hz, got {value!r}")
    return float(value)


def sensors(signals, bandwidth=DEFAULT_SENSOR_BANDWIDTH, name="sensors"):
    """First-order sensor filters ``y' = (u - y) / tau`` with ``tau = 1/(2 pi f_c)``.

    Parameters
    ----------
    signals : sequence of str
        Measured signals; inputs and outputs of the block have these names.
    bandwidth : float, optional
        Cut-off frequency ``f_c`` (Hz), default 100 Hz.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        One state per signal (the measurement); broadcasts over a trailing
        batch axis.
    """
    signals = list(signals)
    tau = 1.0 / (2.0 * np.pi * _bandwidth(bandwidth))

    def updfcn(t, x, u, params):
        return (np.asarray(u, dtype=float) - x) / tau

    def outfcn(t, x, u, params):
        return np.asarray(x, dtype=float)

    return control.nlsys(updfcn, outfcn, inputs=signals, outputs=signals,
                         states=signals, name=name)


def loop_branch(model=None, params=None, *, tau=1e-3, margin=2.0):
    """Branch mechanism for a Choi damper inside a closed loop, free of relay chatter.

    At zero piston velocity the two curves of the Choi model are apart by
    ``dF = F_upper(0, i_max) - F_lower(0, i_max)`` (about 4.1 kN at 2 A).
    The branch follows the sign of the piston acceleration, and the force
    drives that acceleration back with ``a_rel = -F (1/m_s + 1/m_us)``: a
    positive feedback whose gain through the smooth branch weight is
    ``dF (1/m_s + 1/m_us) / (2 a_eps)``. Above 1 the damper acts as a
    relay and chatters at rest (kN force swings, and solver steps of
    microseconds). This returns an :class:`~mrcontrol.AccelerationBranch`
    whose blend scale ``a_eps`` makes that gain ``1 / margin``.

    Trade-off: the hysteresis is resolved for piston accelerations well above
    ``a_eps`` (about 115 m/s^2 for the paper's car, a fraction of what a road
    step produces); at smaller accelerations the damper follows the mean of
    its two curves.

    Parameters
    ----------
    model : ChoiPolynomialDamper, optional
        The damper model; default Choi, corrected coefficients.
    params : QuarterCarParams, optional
        Plant parameters (the body and wheel masses).
    tau : float, optional
        Time constant of the acceleration filter (s), default 1 ms.
    margin : float, optional
        Gain margin of the branch feedback, >= 1; default 2.

    Returns
    -------
    AccelerationBranch
    """
    model = ChoiPolynomialDamper() if model is None else model
    p = _resolve_params(params)
    if not (isinstance(margin, (int, float)) and math.isfinite(margin) and margin >= 1):
        raise ValueError(f"margin must be a finite number >= 1, got {margin!r}")
    gap = float(model.force(0.0, model.i_max, "upper") - model.force(0.0, model.i_max, "lower"))
    a_eps = margin * abs(gap) * (1.0 / p.m_s + 1.0 / p.m_us) / 2.0
    return AccelerationBranch(tau=tau, a_eps=max(a_eps, 1e-3))


def controller_kind(controller):
    """``"force"`` if a controller outputs ``F_desired``, ``"current"`` for ``i_cmd``.

    Parameters
    ----------
    controller : control.NonlinearIOSystem
        A controller block.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If the block has neither output (or both).
    """
    outputs = set(controller.output_labels)
    if outputs == {"F_desired"}:
        return "force"
    if outputs == {"i_cmd"}:
        return "current"
    raise ValueError(
        f"controller {controller.name!r} must have exactly one output, 'F_desired' (N) or "
        f"'i_cmd' (A); it has {controller.output_labels}")


@dataclass
class LoopBlocks:
    """The blocks of a closed loop, before wiring.

    Attributes
    ----------
    plant, damper, driver : control.NonlinearIOSystem
        Quarter car, damper model and current driver (``damper`` and
        ``driver`` are ``None`` for the passive car without MR damper).
    controller : control.NonlinearIOSystem or None
        The controller, ``None`` for the passive car.
    inverse : control.NonlinearIOSystem or None
        Inverse damper model, present when the controller outputs a force.
    sensors : control.NonlinearIOSystem or None
        Sensor filters of the controller's filtered inputs, if any.
    """

    plant: control.NonlinearIOSystem
    controller: control.NonlinearIOSystem | None = None
    inverse: control.NonlinearIOSystem | None = None
    driver: control.NonlinearIOSystem | None = None
    damper: control.NonlinearIOSystem | None = None
    sensors: control.NonlinearIOSystem | None = None

    def systems(self):
        """The blocks that exist, in data-path order."""
        return [b for b in (self.plant, self.sensors, self.controller, self.inverse,
                            self.driver, self.damper) if b is not None]

    def connections(self):
        """Explicit ``interconnect`` connections, one per link of the data path."""
        if self.controller is None:
            return []
        links = [["plant.F_MR", "damper.F_MR"],
                 ["damper.v_rel", "plant.v_rel"],
                 ["damper.i", "driver.i"]]
        if self.inverse is not None:
            links += [["inverse.F_desired", "controller.F_desired"],
                      ["inverse.v_rel", "plant.v_rel"],
                      ["driver.i_cmd", "inverse.i_cmd"]]
        else:
            links += [["driver.i_cmd", "controller.i_cmd"]]
        filtered = set(self.sensors.input_labels) if self.sensors is not None else set()
        for name in self.controller.input_labels:
            source = "damper.F_MR" if name == "F_MR" else f"plant.{name}"
            if name in filtered:
                links += [[f"sensors.{name}", source], [f"controller.{name}", f"sensors.{name}"]]
            else:
                links += [[f"controller.{name}", source]]
        return links


def loop_blocks(controller, damper=None, params=None, *, i_max=None, inverse_model=None,
                driver_time_constant=None, sensor_bandwidth=DEFAULT_SENSOR_BANDWIDTH,
                branch=None):
    """Build (but do not wire) the blocks of a semi-active quarter car.

    Parameters
    ----------
    controller, damper, params, i_max, inverse_model, driver_time_constant, \
sensor_bandwidth, branch
        As for :func:`closed_loop`.

    Returns
    -------
    LoopBlocks
    """
    plant = quarter_car(params, name="plant")
    if controller is None:
        return LoopBlocks(plant=plant)
    if not isinstance(controller, control.NonlinearIOSystem):
        raise TypeError(
            "controller must be a python-control block (see mrcontrol.CONTROLLERS) or None "
            f"for the passive car, got {type(controller).__name__}")
    kind = controller_kind(controller)
    unknown = [s for s in controller.input_labels if s not in SENSOR_SIGNALS]
    if unknown:
        raise ValueError(
            f"controller {controller.name!r} reads {unknown}, which no sensor provides; "
            f"available signals are {', '.join(SENSOR_SIGNALS)}")
    controller = controller.copy(name="controller") if controller.name != "controller" \
        else controller
    model = inverse_model if inverse_model is not None else (
        damper if isinstance(damper, ChoiPolynomialDamper) else ChoiPolynomialDamper())
    if branch is None:
        branch = loop_branch(model, params)
    if damper is None or isinstance(damper, ChoiPolynomialDamper):
        damper = mr_damper(damper, branch=branch)
    elif not isinstance(damper, control.NonlinearIOSystem):
        damper = mr_damper(damper)          # another damper model, e.g. Bouc-Wen
    if sorted(damper.input_labels) != ["i", "v_rel"] or damper.output_labels != ["F_MR"]:
        raise ValueError(
            "damper must have inputs 'v_rel', 'i' and output 'F_MR', got inputs "
            f"{damper.input_labels} and outputs {damper.output_labels}")
    damper = damper if damper.name == "damper" else damper.copy(name="damper")
    i_max = model.i_max if i_max is None else i_max
    driver = current_driver(i_max=i_max, time_constant=driver_time_constant, name="driver")
    inverse = (damper_inverse(model, i_max=i_max, branch=branch, name="inverse")
               if kind == "force" else None)
    filtered = [s for s in controller.input_labels if s in FILTERED_SIGNALS]
    sensor_block = sensors(filtered, sensor_bandwidth) if filtered else None
    return LoopBlocks(plant=plant, controller=controller, inverse=inverse, driver=driver,
                      damper=damper, sensors=sensor_block)


def _zero_damper():
    def outfcn(t, x, u, params):
        shape = np.shape(u)[1:] if np.ndim(u) > 1 else ()
        return np.zeros((2, *shape))

    return control.nlsys(None, outfcn, inputs=[], outputs=["F_MR", "i"], name="no_damper")


def closed_loop(controller, damper=None, params=None, *, i_max=None, inverse_model=None,
                driver_time_constant=None, sensor_bandwidth=DEFAULT_SENSOR_BANDWIDTH,
                branch=None, name="closed_loop"):
    """Wire plant, sensors, controller, inverse model, current driver and damper.

    Parameters
    ----------
    controller : control.NonlinearIOSystem or None
        A controller block (see :data:`mrcontrol.CONTROLLERS`) whose inputs
        are names from :data:`SENSOR_SIGNALS` and whose single output is
        either ``F_desired`` (a desired damper force in N, ``F_MR``
        convention, turned into a current by the inverse model) or
        ``i_cmd`` (a current command in A). ``None`` gives the passive car
        without MR damper (the paper's "uncontrolled" car: only ``c_s``).
    damper : control.NonlinearIOSystem or damper model, optional
        Damper block with inputs ``v_rel``, ``i`` and output ``F_MR``, or a
        model for :func:`mrcontrol.mr_damper` (``ChoiPolynomialDamper(...)``
        or ``SpencerBoucWen()``); the Choi polynomial model with corrected
        coefficients by default. A Choi model gets the branch mechanism
        ``branch``.
    params : QuarterCarParams, optional
        Plant parameters; the paper's by default.
    i_max : float, optional
        Largest coil current (A); the inverse model's ``i_max`` (2 A) by
        default.
    inverse_model : ChoiPolynomialDamper, optional
        Model the inverse block uses to turn desired forces into currents;
        by default the damper's own model if it is a Choi model, else Choi
        with corrected coefficients.
    driver_time_constant : float, optional
        First-order lag of the current driver (s); ``None`` (default, as in
        the paper) is a static saturation.
    sensor_bandwidth : float, optional
        Bandwidth (Hz) of the sensor filters on accelerations and the damper
        force, default 100 Hz.
    branch : AccelerationBranch, optional
        Branch mechanism shared by the Choi damper and inverse blocks;
        default :func:`loop_branch` (no relay chatter at rest).
    name : str, optional
        System name.

    Returns
    -------
    control.InterconnectedSystem
        Input ``x_r``; outputs every plant output, ``F_MR`` (N) and ``i``
        (A), plus the controller's output (``F_desired`` or ``i_cmd``) and,
        for a force controller, the inverse model's ``i_cmd``.

    Raises
    ------
    ValueError
        If the controller reads a signal no sensor provides (the message
        lists the available ones) or has an output other than ``F_desired``
        or ``i_cmd``.
    TypeError
        If ``controller`` is not a python-control block.

    Examples
    --------
    >>> import mrcontrol
    >>> loop = mrcontrol.closed_loop(mrcontrol.skyhook_on_off())
    >>> loop.input_labels
    ['x_r']
    >>> resp = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0)
    """
    blocks = loop_blocks(controller, damper, params, i_max=i_max, inverse_model=inverse_model,
                         driver_time_constant=driver_time_constant,
                         sensor_bandwidth=sensor_bandwidth, branch=branch)
    outputs = [f"plant.{s}" for s in OUTPUT_NAMES]
    labels = list(OUTPUT_NAMES) + ["F_MR", "i"]
    if blocks.controller is None:
        zero = _zero_damper()
        return control.interconnect(
            [blocks.plant, zero], connections=[["plant.F_MR", "no_damper.F_MR"]],
            inplist=["plant.x_r"], inputs=["x_r"],
            outlist=[*outputs, "no_damper.F_MR", "no_damper.i"], outputs=labels, name=name)
    command = blocks.controller.output_labels[0]
    extra_list, extra = [f"controller.{command}"], [command]
    if blocks.inverse is not None:
        extra_list, extra = [*extra_list, "inverse.i_cmd"], [*extra, "i_cmd"]
    return control.interconnect(
        blocks.systems(), connections=blocks.connections(),
        inplist=["plant.x_r"], inputs=["x_r"],
        outlist=[*outputs, "damper.F_MR", "driver.i", *extra_list],
        outputs=[*labels, *extra], name=name)

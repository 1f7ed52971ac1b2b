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
:func:`closed_loop` and the batched simulator (:mod:`mrcontrol.engine.batch`) use
the same blocks and the same wiring.

Controllers read measured signals by name. Signals without direct
feedthrough from the damper force (displacements, velocities, travels, tyre
force) go straight from the plant to the controller; signals with it
(accelerations and the damper force itself) go through a first-order sensor
filter (an accelerometer or load cell with a finite bandwidth), which is also
what keeps the loop free of algebraic loops.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import control

from ..blocks.checks import at_most, positive, sequence
from ..blocks.declaration import block_info, renamed
from ..blocks.sampling import MAX_SAMPLE_TIME, sampled
from ..controllers.registry import CONTROLLERS, make_controller
from ..damper.blocks import current_driver, damper_inverse, mr_damper
from ..damper.choi import ChoiPolynomialDamper, loop_branch
from ..damper.model import as_damper_model
from ..model.plant import quarter_car
from ..model.signals import FILTERED_SIGNALS, OUTPUT_NAMES, SENSOR_SIGNALS
from .parts import (
    DEFAULT_SENSOR_BANDWIDTH,
    _check_faults,
    _damper_and_inverse,
    _picklable,
    _two_branch,
    _zero_damper,
    controller_kind,
    sensors,
)

__all__ = [
    "DEFAULT_SENSOR_BANDWIDTH",
    "LoopBlocks",
    "sensors",
    "loop_blocks",
    "closed_loop",
    "controller_kind",
    "mr_quarter_car",
    "closed_loops",
]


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
        Inverse damper model, present when the controller outputs a force;
        an input ``i`` (a model whose state reads the current) is fed the
        current that flows in the damper.
    sensors : control.NonlinearIOSystem or None
        Sensor filters of the controller's filtered inputs, if any.
    failsafe : control.NonlinearIOSystem or None
        Supervisor between the current command and the driver.
    faults : list of control.NonlinearIOSystem
        Fault blocks, each at its declared site (sensor or current).

    Raises
    ------
    TypeError
        If a block is not a python-control block (``None`` where allowed),
        or ``faults`` is not a sequence of fault blocks.
    """

    plant: control.NonlinearIOSystem
    controller: control.NonlinearIOSystem | None = None
    inverse: control.NonlinearIOSystem | None = None
    driver: control.NonlinearIOSystem | None = None
    damper: control.NonlinearIOSystem | None = None
    sensors: control.NonlinearIOSystem | None = None
    failsafe: control.NonlinearIOSystem | None = None
    faults: list = field(default_factory=list)

    def __post_init__(self):
        for name in ("plant", "controller", "inverse", "driver", "damper", "sensors",
                     "failsafe"):
            value = getattr(self, name)
            if not isinstance(value, control.InputOutputSystem) and \
                    (name == "plant" or value is not None):
                allowed = "" if name == "plant" else " or None"
                raise TypeError(f"{name} must be a python-control block{allowed}, "
                                f"got {type(value).__name__}")
        faults = sequence(self.faults, "faults")
        for k, fault in enumerate(faults):
            info = block_info(fault) if isinstance(fault, control.InputOutputSystem) else None
            if info is None or info.site not in ("sensor", "current"):
                raise TypeError(f"faults[{k}] must be a fault block of mrcontrol.loop.faults, "
                                f"got {type(fault).__name__}")
        self.faults = faults

    def systems(self):
        """The blocks that exist, in data-path order."""
        return [b for b in (self.plant, self.sensors, *self._sensor_faults(), self.controller,
                            self.inverse, self.failsafe, self.driver, *self._current_faults(),
                            self.damper) if b is not None]

    def _sensor_faults(self):
        return [f for f in self.faults if block_info(f).site == "sensor"]

    def _current_faults(self):
        return [f for f in self.faults if block_info(f).site == "current"]

    def connections(self):
        """Explicit ``interconnect`` connections, one per link of the data path.

        road -> plant -> (sensor filters) -> (sensor faults) -> controller
        -> (inverse model) -> (fail-safe) -> driver -> (current faults)
        -> damper -> plant.
        """
        if self.controller is None:
            return []
        links = [["plant.F_MR", "damper.F_MR"], ["damper.v_rel", "plant.v_rel"]]
        # The current command: controller (or inverse model) -> fail-safe -> driver.
        if self.inverse is not None:
            links += [["inverse.F_desired", "controller.F_desired"],
                      ["inverse.v_rel", "plant.v_rel"]]
            if "i" in self.inverse.input_labels:
                # The inverse's copy of the damper state reads the current
                # flowing in the damper, as the damper's own state does.
                links += [["inverse.i", self.current_signal()]]
            command = "inverse.i_cmd"
        else:
            command = "controller.i_cmd"
        if self.failsafe is not None:
            links += [["failsafe.i_cmd", command]]
            command = "failsafe.i_cmd"
        links += [["driver.i_cmd", command]]
        # The current: driver -> current faults -> damper.
        current = "driver.i"
        for fault in self._current_faults():
            links += [[f"{fault.name}.i", current]]
            current = f"{fault.name}.i"
        links += [["damper.i", current]]
        # The measurements: plant or damper -> sensor filter -> sensor faults -> controller.
        filtered = set(self.sensors.input_labels) if self.sensors is not None else set()
        for name in self.controller.input_labels:
            source = "damper.F_MR" if name == "F_MR" else f"plant.{name}"
            if name in filtered:
                links += [[f"sensors.{name}", source]]
                source = f"sensors.{name}"
            for fault in self._sensor_faults():
                if fault.input_labels == [name]:
                    links += [[f"{fault.name}.{name}", source]]
                    source = f"{fault.name}.{name}"
            links += [[f"controller.{name}", source]]
        return links

    def current_signal(self):
        """The block output carrying the current that flows in the damper."""
        faults = self._current_faults()
        return f"{faults[-1].name}.i" if faults else "driver.i"


def loop_blocks(controller, damper=None, car=None, *, i_max=None, inverse_model=None,
                driver_time_constant=None, sensor_bandwidth=DEFAULT_SENSOR_BANDWIDTH,
                branch=None, faults=None, failsafe=None, tyre="linear"):
    """Build (but do not wire) the blocks of a semi-active quarter car.

    Parameters
    ----------
    controller, damper, car, i_max, inverse_model, driver_time_constant, \
sensor_bandwidth, branch, faults, failsafe, tyre
        As for :func:`closed_loop`.

    Returns
    -------
    LoopBlocks
    """
    plant = quarter_car(car, name="plant", tyre=tyre)
    # One rule, whether or not the controller reads a filtered signal.
    sensor_bandwidth = positive(sensor_bandwidth, "sensor_bandwidth")
    if isinstance(controller, str):
        controller = make_controller(controller, argument="controller")
    if controller is None:
        if faults:
            raise ValueError("faults need a controller; the passive car has no sensors, "
                             "driver or MR damper")
        return LoopBlocks(plant=plant)
    if not isinstance(controller, control.NonlinearIOSystem):
        raise TypeError(
            "controller must be a controller name (one of mrcontrol.CONTROLLERS), a "
            "python-control block, or None for the passive car, got "
            f"{type(controller).__name__}")
    kind = controller_kind(controller)
    unknown = [s for s in controller.input_labels if s not in SENSOR_SIGNALS]
    if unknown:
        raise ValueError(
            f"controller {controller.name!r} reads {unknown}, which no sensor provides; "
            f"available signals are {', '.join(SENSOR_SIGNALS)}")
    controller = renamed(controller, "controller")
    damper, inverse, default_i_max = _damper_and_inverse(damper, inverse_model, branch, car,
                                                         kind)
    i_max = default_i_max if i_max is None else i_max
    driver = current_driver(i_max=i_max, time_constant=driver_time_constant, name="driver")
    if inverse is not None:
        inverse = damper_inverse(inverse, i_max=i_max, name="inverse")
    filtered = [s for s in controller.input_labels if s in FILTERED_SIGNALS]
    sensor_block = sensors(filtered, sensor_bandwidth) if filtered else None
    if failsafe is not None:
        info = block_info(failsafe) if isinstance(failsafe, control.NonlinearIOSystem) else None
        if info is None or info.site != "command":
            raise TypeError("failsafe must be a block of mrcontrol.failsafe() (site "
                            f"'command') or None, got {failsafe!r}")
        failsafe = renamed(failsafe, "failsafe")
    return LoopBlocks(plant=plant, controller=controller, inverse=inverse, driver=driver,
                      damper=damper, sensors=sensor_block, failsafe=failsafe,
                      faults=_check_faults(faults, controller))


def closed_loop(controller, damper=None, car=None, *, i_max=None, inverse_model=None,
                driver_time_constant=None, sensor_bandwidth=DEFAULT_SENSOR_BANDWIDTH,
                branch=None, faults=None, failsafe=None, tyre="linear", sample_time=None,
                name="closed_loop"):
    """Wire plant, sensors, controller, inverse model, current driver and damper.

    The data path, each link one explicit ``interconnect`` connection (see
    :meth:`LoopBlocks.connections`)::

        road -> plant -> sensor filters -> [sensor faults] -> controller
             -> inverse model (force laws) -> [fail-safe] -> current driver
             -> [current faults] -> damper -> plant

    Parameters
    ----------
    controller : control.NonlinearIOSystem or None
        A controller block (see :data:`mrcontrol.CONTROLLERS`) whose inputs
        are names from :data:`mrcontrol.model.SENSOR_SIGNALS` and whose single
        output is either ``F_desired`` (a desired damper force in N,
        ``F_MR`` convention, turned into a current by the inverse model) or
        ``i_cmd`` (a current command in A). ``None`` gives the passive car
        without MR damper (the paper's "uncontrolled" car: only ``c_s``).
        The block is renamed ``controller``: the parameters of a block made
        with :func:`mrcontrol.blocks.make_block` (every toolbox controller)
        are then ``controller_*`` in the loop whatever its own name.
    damper : DamperModel or control.NonlinearIOSystem, optional
        A damper model (:class:`mrcontrol.damper.DamperModel`:
        ``ChoiPolynomialDamper(...)``, ``SpencerBoucWen()`` or a user's),
        built into a block by :func:`mrcontrol.damper.mr_damper`, or a damper block
        with inputs ``v_rel``, ``i`` and output ``F_MR``; the Choi
        polynomial model with corrected coefficients by default. A Choi
        model gets the branch mechanism ``branch``. A force controller is
        paired with the inverse of the damper's own model (a block of
        :func:`mrcontrol.damper.mr_damper` carries its model), never silently with
        another one's.
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's by default. Per-simulation overrides
        are python-control parameters, ``params={"plant_m_s": 400.0}`` of
        :func:`mrcontrol.simulate`.
    i_max : float, optional
        Largest coil current (A); the inverse model's ``i_max`` (2 A) by
        default.
    inverse_model : DamperModel, optional
        Model the inverse block uses to turn desired forces into currents
        (:func:`mrcontrol.damper.damper_inverse`), for a deliberate mismatch or a
        damper block without a model; by default the damper's own model.
        The inverse block runs its own copy of the model's state, fed the
        piston velocity and the current that flows in the damper.
    driver_time_constant : float, optional
        First-order lag of the current driver (s); ``None`` (default, as in
        the paper) is a static saturation.
    sensor_bandwidth : float, optional
        Bandwidth (Hz) of the sensor filters on accelerations and the damper
        force, finite and > 0, default 100 Hz; checked whether or not the
        controller reads a filtered signal.
    branch : AccelerationBranch, optional
        Branch mechanism shared by the Choi damper and inverse blocks;
        default :func:`mrcontrol.damper.loop_branch` (no relay chatter at rest). A
        damper block, or a model that has a mechanism of its own
        (:class:`mrcontrol.damper.BranchedDamper`), keeps its own unless this is
        given.
    faults : sequence of fault blocks, optional
        Blocks of :mod:`mrcontrol.loop.faults`, each slotted in at its site: a
        sensor fault between the measurement of its signal and the
        controller, a current fault between the driver and the damper.
        They are renamed ``fault0``, ``fault1``, ... in order.
    failsafe : control.NonlinearIOSystem, optional
        A :func:`mrcontrol.failsafe` supervisor between the current command
        and the driver; its flag is the output ``failsafe_active``.
    tyre : {"linear", "unilateral"}, optional
        Tyre contact model of the plant (see :func:`mrcontrol.quarter_car`).
    sample_time : float, optional
        Sample time in s, in (0, 1], of the ECU: the controller, the inverse
        model and the fail-safe then hold their outputs between samples
        (zero-order hold, :func:`mrcontrol.sampled`), as a control unit
        running at ``1 / sample_time`` Hz does; the driver, damper, faults
        and plant stay continuous. Such a loop runs on the numpy and JAX
        engines (python-control has no hold). ``None`` (default): a
        continuous controller. No effect on the passive car.
    name : str, optional
        System name.

    Returns
    -------
    control.InterconnectedSystem
        Input ``x_r``; outputs every plant output, ``F_MR`` (N) and ``i``
        (A, the current in the damper), plus the controller's output
        (``F_desired`` or ``i_cmd``) and, for a force controller, the
        inverse model's ``i_cmd``; with a fail-safe instead the supervised
        ``i_cmd`` and ``failsafe_active``. It pickles (save it, or ship it to
        a dask worker) when the blocks given do, as every toolbox block does.

    Raises
    ------
    ValueError
        If the controller reads a signal no sensor provides (the message
        lists the available ones), has an output other than ``F_desired``
        or ``i_cmd``, or a sensor fault acts on a signal it does not read;
        if a force controller meets a damper model without an inverse, or a
        damper block without a model and no ``inverse_model``; if ``branch``
        is given but no two-branch model uses it; if ``sample_time`` is not
        in (0, 1] s, or ``sensor_bandwidth`` not finite and > 0.
    TypeError
        If ``controller`` is not a python-control block, ``damper`` or
        ``inverse_model`` is not a damper model (or block), or a fault or
        fail-safe is not a block of mrcontrol's.

    Examples
    --------
    >>> import mrcontrol
    >>> loop = mrcontrol.closed_loop(mrcontrol.controllers.skyhook_on_off())
    >>> loop.input_labels
    ['x_r']
    >>> resp = mrcontrol.simulate(loop, mrcontrol.paper_step(), 1.0)
    """
    if sample_time is not None:
        sample_time = at_most(positive(sample_time, "sample_time"), MAX_SAMPLE_TIME,
                              "sample_time")
    blocks = loop_blocks(controller, damper, car, i_max=i_max, inverse_model=inverse_model,
                         driver_time_constant=driver_time_constant,
                         sensor_bandwidth=sensor_bandwidth, branch=branch, faults=faults,
                         failsafe=failsafe, tyre=tyre)
    if sample_time is not None and blocks.controller is not None:
        blocks = dataclasses.replace(blocks, **{
            part: sampled(block, sample_time) for part in ("controller", "inverse", "failsafe")
            if (block := getattr(blocks, part)) is not None})
    outputs = [f"plant.{s}" for s in OUTPUT_NAMES]
    labels = list(OUTPUT_NAMES) + ["F_MR", "i"]
    if blocks.controller is None:
        zero = _zero_damper()
        return _picklable(control.interconnect(
            [blocks.plant, zero], connections=[["plant.F_MR", "no_damper.F_MR"]],
            inplist=["plant.x_r"], inputs=["x_r"],
            outlist=[*outputs, "no_damper.F_MR", "no_damper.i"], outputs=labels, name=name))
    command = blocks.controller.output_labels[0]
    if blocks.failsafe is not None:
        # The supervised command and the flag; the raw command may be NaN
        # during a fault, which is what the fail-safe is there to absorb.
        extra_list = ["failsafe.i_cmd", "failsafe.failsafe_active"]
        extra = ["i_cmd", "failsafe_active"]
    else:
        extra_list, extra = [f"controller.{command}"], [command]
        if blocks.inverse is not None:
            extra_list, extra = [*extra_list, "inverse.i_cmd"], [*extra, "i_cmd"]
    return _picklable(control.interconnect(
        blocks.systems(), connections=blocks.connections(),
        inplist=["plant.x_r"], inputs=["x_r"],
        outlist=[*outputs, "damper.F_MR", blocks.current_signal(), *extra_list],
        outputs=[*labels, *extra], name=name))


def mr_quarter_car(damper=None, driver=None, car=None, name="mr_car", *, tyre="linear"):
    """Plant + current driver + MR damper, interconnected by signal names.

    Parameters
    ----------
    damper : control.NonlinearIOSystem or DamperModel, optional
        A damper block with inputs ``v_rel``, ``i`` and output ``F_MR``, or
        a damper model for :func:`mrcontrol.damper.mr_damper` (a Choi model gets
        the loop-safe branch blend); default :func:`mrcontrol.damper.mr_damper`
        (Choi, corrected coefficients) with the loop-safe branch blend of
        :func:`mrcontrol.damper.loop_branch`, which keeps the car at rest from
        chattering. Pass ``SpencerBoucWen()`` for the Bouc-Wen model.
    driver : control.NonlinearIOSystem, optional
        A block with input ``i_cmd`` and output ``i``; default
        :func:`mrcontrol.damper.current_driver` (saturation to [0, 2] A, no lag).
    car : QuarterCarParams or dict, optional
        Plant parameters, passed to :func:`mrcontrol.quarter_car`.
    name : str, optional
        System name, default ``"mr_car"``.
    tyre : {"linear", "unilateral"}, optional
        Tyre contact model of the plant.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``x_r`` (m) and ``i_cmd`` (A); outputs all plant outputs plus
        ``F_MR`` (N) and ``i`` (A).

    Raises
    ------
    TypeError
        If ``damper`` is neither a block nor a damper model, or ``driver``
        is not a block.
    ValueError
        If a block lacks one of its signals (the message names it).

    Examples
    --------
    >>> import mrcontrol
    >>> car = mrcontrol.mr_quarter_car()
    >>> car.input_labels
    ['x_r', 'i_cmd']

    ``simulate(mr_quarter_car(), step(0.1, 0.5), 4.0, inputs={"i_cmd": 1.0})``
    runs the passive car with the damper held at 1 A.
    """
    plant = quarter_car(car, tyre=tyre)             # checks car first
    damper = ChoiPolynomialDamper() if damper is None else damper
    if not isinstance(damper, control.InputOutputSystem):
        model = as_damper_model(damper, "damper")
        two_branch = _two_branch(model) and getattr(model, "branch", None) is None
        damper = mr_damper(model, branch=loop_branch(model, car) if two_branch else None)
    driver = current_driver() if driver is None else driver
    for argument, block, ins, outs in (("damper", damper, ("v_rel", "i"), ("F_MR",)),
                                       ("driver", driver, ("i_cmd",), ("i",))):
        if not isinstance(block, control.InputOutputSystem):
            raise TypeError(f"{argument} must be a python-control I/O system, got "
                            f"{type(block).__name__}")
        missing = [s for s in ins if s not in block.input_labels]
        missing += [s for s in outs if s not in block.output_labels]
        if missing:
            raise ValueError(f"{argument}: block {block.name!r} lacks the signals {missing}")
    outputs = list(plant.output_labels) + ["F_MR", "i"]
    return _picklable(control.interconnect([plant, driver, damper], inputs=["x_r", "i_cmd"],
                                           outputs=outputs, name=name))


def closed_loops(controllers, *, damper=None, car=None, **loop_options):
    """Closed loops by name: ``{name: system}`` from names, blocks, ``None`` or systems.

    Parameters
    ----------
    controllers : str, sequence of str, or dict
        Controller names of :data:`mrcontrol.CONTROLLERS` (``"passive"`` for
        the car without MR damper), or a dict ``{name: controller}`` whose
        values are names, controller blocks, ``None`` (passive) or systems
        already wired (anything with a road input ``x_r``, used as it is).
    damper, car, **loop_options
        Passed to :func:`closed_loop`.

    Returns
    -------
    dict
        ``{name: control.InterconnectedSystem}``, in the order given.

    Raises
    ------
    ValueError
        If no controller is given or a name is unknown (the message lists the
        known ones).
    TypeError
        If a value is neither a name, ``None`` nor a python-control system.
    """
    if isinstance(controllers, dict):
        items = list(controllers.items())
    else:
        names = [controllers] if isinstance(controllers, str) else \
            sequence(controllers, "controllers")
        if not all(isinstance(name, str) for name in names):
            raise TypeError("controllers must be names, or a dict {name: controller} for "
                            f"blocks and systems, got {names!r}")
        items = [(name, name) for name in names]
    if not items:
        raise ValueError("controllers must name at least one controller")
    systems = {}
    for name, controller in items:
        if isinstance(controller, str):
            if controller not in CONTROLLERS:
                raise ValueError(f"controllers: unknown controller {controller!r}; available "
                                 f"controllers are {', '.join(CONTROLLERS)}")
        elif controller is not None and not isinstance(controller, control.InputOutputSystem):
            raise TypeError(f"controllers[{name!r}] must be a name, None or a python-control "
                            f"block, got {type(controller).__name__}")
        if controller is None or isinstance(controller, str) or \
                "x_r" not in controller.input_labels:
            controller = closed_loop(controller, damper=damper, car=car, **loop_options)
        systems[str(name)] = controller
    return systems

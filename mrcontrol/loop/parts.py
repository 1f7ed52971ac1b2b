"""The parts of the semi-active loop before it is wired (for :mod:`mrcontrol.loop.closedloop`).

The sensor filters, the controller's kind, the fault blocks' sites, and the
pairing of a damper with the inverse of its own model. The wiring itself is
:meth:`mrcontrol.loop.LoopBlocks.connections`, the only one.
"""

from __future__ import annotations

from functools import partial

import control
import numpy as np

from ..blocks.checks import positive, sequence
from ..blocks.declaration import block_info, make_block, namespace, renamed
from ..damper.blocks import mr_damper
from ..damper.choi import ChoiPolynomialDamper, loop_branch
from ..damper.model import as_damper_model, offers_inverse
from ..model.signals import SENSOR_SIGNALS, check_signal_names

__all__ = ["DEFAULT_SENSOR_BANDWIDTH", "sensors", "controller_kind"]

#: Default sensor bandwidth (Hz) of the filtered signals.
DEFAULT_SENSOR_BANDWIDTH = 100.0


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

    Raises
    ------
    TypeError
        If ``signals`` is not a sequence of signal names.
    ValueError
        If ``signals`` is empty, repeats a name or names a signal that is not
        in :data:`mrcontrol.model.SENSOR_SIGNALS`, or ``bandwidth`` is not > 0.
    """
    signals = check_signal_names(sequence(signals, "signals"), SENSOR_SIGNALS, "signals")
    if not signals or len(set(signals)) != len(signals):
        raise ValueError(f"signals must name at least one signal, each once, got {signals}")
    bandwidth = positive(bandwidth, "sensor_bandwidth")
    tau = 1.0 / (2.0 * np.pi * bandwidth)
    return make_block(partial(_filter_rate, tau), _measurement, inputs=signals,
                      outputs=signals, states=signals, name=name, feedthrough={},
                      rebuild=partial(sensors, signals, bandwidth),
                      key=("sensors", tuple(signals), tau), max_step=tau)


def _filter_rate(tau, t, x, u, params):
    return (u - x) / tau


def _measurement(t, x, u, params):
    return 1.0 * x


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
    TypeError
        If ``controller`` is not a python-control block.
    ValueError
        If the block has neither output (or both).
    """
    if not isinstance(controller, control.InputOutputSystem):
        raise TypeError("controller must be a python-control block (control.NonlinearIOSystem), "
                        f"got {type(controller).__name__}")
    outputs = set(controller.output_labels)
    if outputs == {"F_desired"}:
        return "force"
    if outputs == {"i_cmd"}:
        return "current"
    raise ValueError(
        f"controller {controller.name!r} must have exactly one output, 'F_desired' (N) or "
        f"'i_cmd' (A); it has {controller.output_labels}")


def _check_faults(faults, controller):
    """Fault blocks renamed ``fault0``, ``fault1``, ... after checking their sites."""
    if faults is None:
        return []
    if isinstance(faults, control.InputOutputSystem):
        faults = [faults]
    checked = []
    for k, fault in enumerate(faults):
        info = block_info(fault) if isinstance(fault, control.NonlinearIOSystem) else None
        if info is None or info.site not in ("sensor", "current"):
            raise TypeError(
                f"faults[{k}] must be a fault block of mrcontrol.loop.faults (site 'sensor' or "
                f"'current'), got {fault!r}")
        if info.site == "sensor":
            signal = fault.input_labels[0]
            if controller is None or signal not in controller.input_labels:
                reads = [] if controller is None else controller.input_labels
                raise ValueError(
                    f"faults[{k}] acts on sensor signal {signal!r}, which the controller "
                    f"does not read; it reads {reads}")
        checked.append(renamed(fault, f"fault{k}"))
    return checked


def _two_branch(model):
    return callable(getattr(model, "with_branch", None))


def _damper_and_inverse(damper, inverse_model, branch, car, kind):
    """The damper block, the inverse's model (``None`` without one), the default i_max.

    Each damper is paired with the inverse of its own model: a model given
    as ``damper``, or the model a block of :func:`mrcontrol.damper.mr_damper`
    carries (``block.damper_model``), unless ``inverse_model`` names another.
    A two-branch model (Choi) without a branch mechanism of its own gets
    ``branch``, by default :func:`mrcontrol.damper.loop_branch` of the inverse
    model (if given) or the damper model.
    """
    damper = ChoiPolynomialDamper() if damper is None else damper
    if isinstance(damper, control.InputOutputSystem):
        block, model = damper, getattr(damper, "damper_model", None)
    else:
        block, model = None, as_damper_model(damper, "damper")
    if inverse_model is not None:
        inverse_model = as_damper_model(inverse_model, "inverse_model")
    explicit = branch is not None
    if not explicit:
        unbranched = [m for m in (inverse_model, None if block is not None else model)
                      if _two_branch(m) and getattr(m, "branch", None) is None]
        branch = loop_branch(unbranched[0], car) if unbranched else None
    used = False
    if block is None:
        used = _two_branch(model)
        block = mr_damper(model, branch=branch if used else None)
        model = block.damper_model
    if sorted(block.input_labels) != ["i", "v_rel"] or block.output_labels != ["F_MR"]:
        raise ValueError(
            "damper must have inputs 'v_rel', 'i' and output 'F_MR', got inputs "
            f"{block.input_labels} and outputs {block.output_labels}")
    inverse = None
    if kind == "force":
        if inverse_model is not None:
            used = used or _two_branch(inverse_model)
            inverse = inverse_model.with_branch(branch) if _two_branch(inverse_model) \
                else inverse_model
        elif model is not None:
            inverse = model
        else:
            raise ValueError(
                f"damper: the block {block.name!r} carries no damper model, so the force "
                "controller's desired force has no inverse for it; build the block with "
                "mrcontrol.damper.mr_damper(model), pass the model itself, or pass inverse_model=")
        if not offers_inverse(inverse):
            argument = "inverse_model" if inverse_model is not None else "damper"
            raise ValueError(
                f"{argument}: the damper model {inverse!r} offers no inverse (current_xp), "
                "which a force controller (output 'F_desired') needs; use a current "
                "controller (output 'i_cmd') or pass an inverse_model that has one")
    if explicit and not used:
        raise ValueError("branch applies to a two-branch damper model (Choi) that closed_loop "
                         "builds a block from; this loop has none (a damper block keeps its "
                         "own branch mechanism)")
    source = next((m for m in (inverse, inverse_model, model) if m is not None), None)
    return renamed(block, "damper"), inverse, (2.0 if source is None else source.i_max)


def _no_force(t, x, u, params):
    return namespace(x, u).zeros((2, *u.shape[1:]))


def _zero_damper():
    return make_block(None, _no_force, inputs=[], outputs=["F_MR", "i"], name="no_damper",
                      feedthrough={}, key=("no_damper",))


def _interconnect_call(system, method, t, x, u, params):
    """python-control's own update or output function of an interconnect."""
    system._update_params(params)
    return getattr(system, method)(t, x, u)


def _picklable(system):
    """An interconnect whose functions pickle (python-control's own are closures).

    The same functions as python-control's, bound with :func:`functools.partial`
    instead of a closure, so that :mod:`pickle` (and dask, which ships a
    system with it) can save and load a wired loop.
    """
    system.updfcn = partial(_interconnect_call, system, "_rhs")
    system.outfcn = partial(_interconnect_call, system, "_out")
    return system

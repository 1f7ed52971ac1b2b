"""Quarter car with an MR damper and its current driver, as one system."""

import control as ct

from .blocks import current_driver, mr_damper

__all__ = ["mr_quarter_car"]


def mr_quarter_car(damper=None, driver=None, params=None, name="mr_car"):
    """Plant + current driver + MR damper, interconnected by signal names.

    Parameters
    ----------
    damper : control.NonlinearIOSystem, optional
        A damper block with inputs ``v_rel``, ``i`` and output ``F_MR``;
        default :func:`mr_damper` (Choi, corrected coefficients) with the
        loop-safe branch blend of :func:`mrcontrol.loop_branch`, which keeps
        the car at rest from chattering. Pass
        ``mr_damper(SpencerBoucWen())`` for the Bouc-Wen model.
    driver : control.NonlinearIOSystem, optional
        A block with input ``i_cmd`` and output ``i``; default
        :func:`current_driver` (saturation to [0, 2] A, no lag).
    params : dict, optional
        Plant parameters, passed to :func:`mrcontrol.plant.quarter_car`.
    name : str, optional
        System name, default ``"mr_car"``.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``x_r`` (m) and ``i_cmd`` (A); outputs all plant outputs plus
        ``F_MR`` (N) and ``i`` (A).

    Examples
    --------
    >>> from mrcontrol.damper import mr_quarter_car
    >>> car = mr_quarter_car()
    >>> car.input_labels
    ['x_r', 'i_cmd']

    ``simulate(mr_quarter_car(), step(0.1, 0.5), 4.0, inputs={"i_cmd": 1.0})``
    runs the passive car with the damper held at 1 A.
    """
    # Imported here: the closed-loop module imports this package.
    from ..closedloop import loop_branch
    from ..plant import quarter_car

    plant = quarter_car(params)
    damper = mr_damper(branch=loop_branch(params=params)) if damper is None else damper
    driver = current_driver() if driver is None else driver
    for block, ins, outs in ((damper, ("v_rel", "i"), ("F_MR",)),
                             (driver, ("i_cmd",), ("i",))):
        if not isinstance(block, ct.NonlinearIOSystem):
            raise TypeError(f"expected a python-control I/O system, got {type(block).__name__}")
        missing = [s for s in ins if s not in block.input_labels]
        missing += [s for s in outs if s not in block.output_labels]
        if missing:
            raise ValueError(f"block {block.name!r} lacks the signals {missing}")
    outputs = list(plant.output_labels) + ["F_MR", "i"]
    return ct.interconnect([plant, driver, damper], inputs=["x_r", "i_cmd"],
                           outputs=outputs, name=name)

"""Controllers by name, for :func:`mrcontrol.compare` and the command line."""

from __future__ import annotations

from .linear import lqr_controller, pid_controller
from .paper_fuzzy import fuzzy_controller
from .semiactive import (
    add_controller,
    constant_current,
    groundhook,
    hybrid_skyhook_groundhook,
    sh_add,
    skyhook,
    skyhook_on_off,
)

__all__ = ["CONTROLLERS", "make_controller"]


def _constant_max(**kwargs):
    i_max = kwargs.pop("i_max", 2.0)
    return constant_current(i_max, i_max=i_max, **kwargs)


#: Factories of the toolbox's controllers by name; ``"passive"`` is the car
#: without MR damper (``None`` to :func:`mrcontrol.closed_loop`).
CONTROLLERS = {
    "passive": None,
    "constant_0A": constant_current,
    "constant_max": _constant_max,
    "fuzzy": fuzzy_controller,
    "skyhook_on_off": skyhook_on_off,
    "skyhook": skyhook,
    "groundhook": groundhook,
    "hybrid": hybrid_skyhook_groundhook,
    "add": add_controller,
    "sh_add": sh_add,
    "pid": pid_controller,
    "lqr": lqr_controller,
    "lqr_dyke": lambda **kw: lqr_controller(mode="dyke", **kw),
}


def make_controller(name, *, argument="name", **kwargs):
    """Build a controller block by name.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    argument : str, optional
        The argument's name in error messages (``"controller"`` where
        :func:`mrcontrol.closed_loop` resolves a name).
    **kwargs
        Passed to the factory.

    Returns
    -------
    control.NonlinearIOSystem or None
        ``None`` for ``"passive"``.

    Raises
    ------
    ValueError
        If ``name`` is unknown; the message lists the valid names.
    """
    if not isinstance(name, str):
        raise TypeError(f"{argument} must be a controller name (str), got {name!r}; available "
                        f"controllers are {', '.join(CONTROLLERS)}")
    if name not in CONTROLLERS:
        raise ValueError(f"{argument}: unknown controller {name!r}; available controllers are "
                         f"{', '.join(CONTROLLERS)}")
    factory = CONTROLLERS[name]
    if factory is None:
        if kwargs:
            raise ValueError("the passive car takes no controller arguments")
        return None
    return factory(**kwargs)

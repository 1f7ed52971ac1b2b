"""The signal vocabulary: every signal name of mrcontrol, its meaning and unit.

One place for the names the plant, the closed loop, the controllers, the
metrics and the plots share:

* :data:`STATE_NAMES`, :data:`INPUT_NAMES`, :data:`OUTPUT_NAMES` of the plant;
* :data:`SENSOR_SIGNALS`, what a controller may read, and
  :data:`FILTERED_SIGNALS`, the ones measured through a sensor filter
  because they depend directly on the damper force;
* :data:`SIGNAL_DESCRIPTIONS`, meaning and SI unit of every signal.
"""

from __future__ import annotations

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "SENSOR_SIGNALS",
    "FILTERED_SIGNALS",
    "SIGNAL_DESCRIPTIONS",
    "check_signal_names",
]

#: Plant state names (displacements in m, velocities in m/s).
STATE_NAMES = ("x_p", "x_s", "x_us", "v_p", "v_s", "v_us")

#: Plant input names: road profile (m) and damper force (N).
INPUT_NAMES = ("x_r", "F_MR")

#: Plant output names, in order.
OUTPUT_NAMES = (
    "x_p", "x_s", "x_us",
    "v_p", "v_s", "v_us",
    "a_p", "a_s", "a_us",
    "v_rel", "a_rel",
    "suspension_travel", "seat_travel", "tyre_force",
)

#: Signals a controller may read: every plant output and the damper force.
SENSOR_SIGNALS = (*OUTPUT_NAMES, "F_MR")

#: Signals measured through a first-order sensor filter: they depend directly
#: on the damper force (or are it), so reading them unfiltered would close an
#: algebraic loop.
FILTERED_SIGNALS = ("a_p", "a_s", "a_us", "a_rel", "F_MR")

#: Meaning and SI unit of every signal of the plant and the closed loop.
SIGNAL_DESCRIPTIONS = {
    "x_r": ("road profile height under the tyre", "m"),
    "F_MR": ("controllable damper force, positive resisting extension", "N"),
    "x_p": ("seat (passenger) displacement", "m"),
    "x_s": ("sprung mass (body) displacement", "m"),
    "x_us": ("unsprung mass (wheel) displacement", "m"),
    "v_p": ("seat velocity", "m/s"),
    "v_s": ("sprung mass velocity", "m/s"),
    "v_us": ("unsprung mass velocity", "m/s"),
    "a_p": ("seat acceleration", "m/s^2"),
    "a_s": ("sprung mass acceleration", "m/s^2"),
    "a_us": ("unsprung mass acceleration", "m/s^2"),
    "v_rel": ("piston (relative) velocity v_s - v_us, positive in extension", "m/s"),
    "a_rel": ("piston acceleration a_s - a_us", "m/s^2"),
    "suspension_travel": ("suspension deflection x_s - x_us", "m"),
    "seat_travel": ("seat deflection x_p - x_s", "m"),
    "tyre_force": ("dynamic tyre force k_t (x_r - x_us), positive in compression", "N"),
    "i": ("coil current flowing in the damper", "A"),
    "i_cmd": ("current command to the driver", "A"),
    "F_desired": ("damper force asked for by a force controller", "N"),
    "failsafe_active": ("1 while the fail-safe overrides the command, else 0", "-"),
}


def check_signal_names(names, available, argument):
    """Check that every name is one of ``available``.

    Parameters
    ----------
    names : str or sequence of str
        Names to check.
    available : sequence of str
        Accepted names.
    argument : str
        Name of the argument being checked, used in the error message.

    Returns
    -------
    list of str
        ``names`` as a list.

    Raises
    ------
    ValueError
        If a name is not available; the message lists the accepted names.
    TypeError
        If a name is not a string.
    """
    if isinstance(names, str):
        names = [names]
    try:
        names = list(names)
    except TypeError:
        raise TypeError(f"{argument} must be a signal name or a sequence of them, "
                        f"got {names!r}") from None
    if isinstance(available, (str, bytes)) or not hasattr(available, "__contains__") or \
            not hasattr(available, "__iter__") or not all(isinstance(a, str) for a in available):
        raise TypeError(f"available must be a sequence of signal names, got {available!r}")
    for item in names:
        if not isinstance(item, str):
            raise TypeError(f"{argument} must hold signal names (str), got {item!r}")
        if item not in available:
            raise ValueError(
                f"{argument}: unknown signal {item!r}; available signals are "
                f"{', '.join(available)}")
    return names

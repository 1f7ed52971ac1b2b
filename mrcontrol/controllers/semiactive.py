"""Classical semi-active control laws as python-control blocks.

Every law is a static :class:`control.NonlinearIOSystem` named
``controller`` whose inputs are measured signals (names of
:data:`mrcontrol.SENSOR_SIGNALS`) and whose single output is either

* ``i_cmd`` (A) -- on-off laws switch the coil current between ``i_min``
  and ``i_max`` directly, or
* ``F_desired`` (N) -- continuous laws ask for a damper force in the
  ``F_MR`` convention (positive resisting extension); the closed loop turns
  it into the nearest achievable current with the inverse damper model, so
  a force the damper cannot give (the wrong sign, or too large) is clipped
  into its range, and a request of zero gives the damper's minimum force.

Sign conventions: the damper force acts as ``-F_MR`` on the body and
``+F_MR`` on the wheel, and ``v_rel = v_s - v_us`` is positive in extension.
An ideal skyhook damper pushes the body with ``-c_sky v_s``, so the wanted
damper force is ``F_MR = c_sky v_s``, which a passive device can only give
when it has the sign of ``v_rel``.

References
----------
.. [1] D. Karnopp, M. J. Crosby, R. A. Harwood, "Vibration control using
   semi-active force generators", J. Eng. Industry 96(2), 1974.
.. [2] F. D. Goncalves, M. Ahmadian, "A hybrid control policy for
   semi-active vehicle suspensions", Shock and Vibration 10, 2003.
.. [3] S. M. Savaresi, E. Silani, S. Bittanti, "Acceleration-Driven-Damper
   (ADD): an optimal control algorithm for comfort-oriented semiactive
   suspensions", J. Dyn. Sys. Meas. Control 127(2), 2005.
.. [4] S. M. Savaresi, C. Spelta, "Mixed sky-hook and ADD: approaching the
   filtering limits of a semi-active suspension", J. Dyn. Sys. Meas.
   Control 129(4), 2007.
"""

from __future__ import annotations

import numpy as np

from ._block import check_value, static_controller

__all__ = [
    "constant_current",
    "skyhook_on_off",
    "skyhook",
    "groundhook",
    "hybrid_skyhook_groundhook",
    "add_controller",
    "sh_add",
]


def _currents(i_min, i_max):
    i_max = check_value(i_max, "i_max", low=0.0, low_open=True)
    i_min = check_value(i_min, "i_min", low=0.0, high=i_max)
    return {"i_min": i_min, "i_max": i_max}


def constant_current(current=0.0, i_max=2.0, name="controller"):
    """Hold the damper at a constant current (a passive MR damper).

    ``current = 0`` and ``current = i_max`` are the two passive bounds of the
    MR car.

    Parameters
    ----------
    current : float, optional
        Coil current (A), in [0, i_max]; default 0.
    i_max : float, optional
        Largest current (A), default 2.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        No inputs, output ``i_cmd``; parameter ``{name}_current``.
    """
    i_max = check_value(i_max, "i_max", low=0.0, low_open=True)
    current = check_value(current, "current", low=0.0, high=i_max)
    return static_controller(lambda s, p: p["current"], [], "i_cmd",
                             {"current": current}, name, "constant current")


def skyhook_on_off(i_max=2.0, i_min=0.0, name="controller"):
    """On-off skyhook (Karnopp 1974): ``i_max`` if ``v_s v_rel >= 0`` else ``i_min``.

    Parameters
    ----------
    i_max, i_min : float, optional
        Currents (A) of the "hard" and "soft" states; 2 and 0 by default.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_rel``; output ``i_cmd``.
    """
    def law(s, p):
        return np.where(s["v_s"] * s["v_rel"] >= 0.0, p["i_max"], p["i_min"])

    return static_controller(law, ["v_s", "v_rel"], "i_cmd", _currents(i_min, i_max),
                             name, "on-off skyhook")


def skyhook(c_sky=3000.0, name="controller"):
    """Continuous (clipped) skyhook: ``F = c_sky v_s`` when ``v_s v_rel > 0``, else 0.

    Parameters
    ----------
    c_sky : float, optional
        Skyhook damping (N s/m), >= 0; default 3000.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_rel``; output ``F_desired``; parameter
        ``{name}_c_sky``.
    """
    c_sky = check_value(c_sky, "c_sky", low=0.0)

    def law(s, p):
        return np.where(s["v_s"] * s["v_rel"] > 0.0, p["c_sky"] * s["v_s"], 0.0)

    return static_controller(law, ["v_s", "v_rel"], "F_desired", {"c_sky": c_sky}, name,
                             "skyhook")


def groundhook(c_ground=1500.0, name="controller"):
    """Groundhook: ``F = -c_ground v_us`` when ``-v_us v_rel > 0``, else 0.

    The ideal groundhook damper pushes the wheel with ``-c_ground v_us``;
    the damper acts as ``+F_MR`` on the wheel.

    Parameters
    ----------
    c_ground : float, optional
        Groundhook damping (N s/m), >= 0; default 1500.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_us``, ``v_rel``; output ``F_desired``.
    """
    c_ground = check_value(c_ground, "c_ground", low=0.0)

    def law(s, p):
        return np.where(-s["v_us"] * s["v_rel"] > 0.0, -p["c_ground"] * s["v_us"], 0.0)

    return static_controller(law, ["v_us", "v_rel"], "F_desired", {"c_ground": c_ground},
                             name, "groundhook")


def hybrid_skyhook_groundhook(gain=3000.0, alpha=0.7, name="controller"):
    """Hybrid skyhook-groundhook (Goncalves & Ahmadian 2003).

    ``F = gain (alpha s_sky + (1 - alpha) s_ground)`` with
    ``s_sky = v_s`` if ``v_s v_rel > 0`` else 0 and ``s_ground = -v_us`` if
    ``-v_us v_rel > 0`` else 0. ``alpha = 1`` is skyhook, ``0`` groundhook.

    Parameters
    ----------
    gain : float, optional
        Damping gain (N s/m), >= 0; default 3000.
    alpha : float, optional
        Weight of the skyhook part, in [0, 1]; default 0.7.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_us``, ``v_rel``; output ``F_desired``.
    """
    gain = check_value(gain, "gain", low=0.0)
    alpha = check_value(alpha, "alpha", low=0.0, high=1.0)

    def law(s, p):
        sky = np.where(s["v_s"] * s["v_rel"] > 0.0, s["v_s"], 0.0)
        ground = np.where(-s["v_us"] * s["v_rel"] > 0.0, -s["v_us"], 0.0)
        return p["gain"] * (p["alpha"] * sky + (1.0 - p["alpha"]) * ground)

    return static_controller(law, ["v_s", "v_us", "v_rel"], "F_desired",
                             {"gain": gain, "alpha": alpha}, name, "hybrid skyhook-groundhook")


def add_controller(i_max=2.0, i_min=0.0, name="controller"):
    """Acceleration-driven damper, ADD (Savaresi et al. 2005).

    ``i_max`` if ``a_s v_rel > 0`` else ``i_min``: optimal for body
    acceleration without road preview. ``a_s`` is read through the sensor
    filter of the closed loop.

    Parameters
    ----------
    i_max, i_min : float, optional
        Currents (A); 2 and 0 by default.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``a_s``, ``v_rel``; output ``i_cmd``.
    """
    def law(s, p):
        return np.where(s["a_s"] * s["v_rel"] > 0.0, p["i_max"], p["i_min"])

    return static_controller(law, ["a_s", "v_rel"], "i_cmd", _currents(i_min, i_max), name,
                             "ADD")


def sh_add(alpha=2 * np.pi * 1.7, i_max=2.0, i_min=0.0, name="controller"):
    """Mixed skyhook-ADD (Savaresi & Spelta 2007).

    Skyhook (``v_s v_rel > 0``) where ``a_s^2 - alpha^2 v_s^2 <= 0``, i.e.
    where the body motion is dominated by low frequencies, ADD
    (``a_s v_rel > 0``) elsewhere; on-off current.

    Parameters
    ----------
    alpha : float, optional
        Crossover frequency (rad/s), > 0; default 2 pi 1.7 (near the body
        mode).
    i_max, i_min : float, optional
        Currents (A); 2 and 0 by default.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``a_s``, ``v_s``, ``v_rel``; output ``i_cmd``.
    """
    alpha = check_value(alpha, "alpha", low=0.0, low_open=True)

    def law(s, p):
        use_skyhook = s["a_s"] ** 2 - p["alpha"] ** 2 * s["v_s"] ** 2 <= 0.0
        on = np.where(use_skyhook, s["v_s"] * s["v_rel"] > 0.0, s["a_s"] * s["v_rel"] > 0.0)
        return np.where(on, p["i_max"], p["i_min"])

    return static_controller(law, ["a_s", "v_s", "v_rel"], "i_cmd",
                             {"alpha": alpha, **_currents(i_min, i_max)}, name, "SH-ADD")

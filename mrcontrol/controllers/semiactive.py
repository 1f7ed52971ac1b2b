"""Classical semi-active control laws as python-control blocks.

Every law is a static :class:`control.NonlinearIOSystem` named
``controller`` whose inputs are measured signals (names of
:data:`mrcontrol.model.SENSOR_SIGNALS`) and whose single output is either

* ``i_cmd`` (A) -- on-off laws switch the coil current between ``i_min``
  and ``i_max`` directly, or
* ``F_desired`` (N) -- continuous laws ask for a damper force in the
  ``F_MR`` convention (positive resisting extension); the closed loop turns
  it into the nearest achievable current with the inverse damper model, so
  a force the damper cannot give (the wrong sign, or too large) is clipped
  into its range, and a request of zero gives the damper's minimum force.

On-off laws switch with a smooth step of a documented width,
``i_min + (i_max - i_min) (1 + tanh(s / width)) / 2`` for a switching
function ``s``, and the continuous laws use the same smooth indicator for
their condition: an exact switch makes the right-hand side discontinuous, and
where ``s`` chatters about zero an adaptive solver then creeps along with
microsecond steps. Outside ``|s| > 3 width`` the smooth law is the exact one
to 0.25 % of the current range; ``width = 0`` gives the exact switch (use it
with the fixed-step :func:`mrcontrol.simulate_batch`).

The width must stay well below the values ``s`` takes on the road driven,
or the law never switches: on an ISO 8608 class C road at 10-20 m/s the
median of ``|a_s v_rel|`` is only 0.03-0.07 m^2/s^3 (against tens on the
paper's 0.1 m step). A width of 0.5 m^2/s^3, the default of ADD and SH-ADD
before, kept their current near ``(i_min + i_max) / 2`` there: a damper held
at about 1 A, 50-60 % worse than the passive car in ISO 2631-1 ``a_w``. The
defaults are now 1e-3 (m^2/s^2 or m^2/s^3), below 5 % of the median on class
C and within 0.1 % of the exact switch's ``a_w`` there (``tests/test_controllers.py``).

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

from ..blocks.declaration import namespace
from ._block import check_value, static_controller

__all__ = [
    "constant_current",
    "skyhook_on_off",
    "skyhook",
    "groundhook",
    "hybrid_skyhook_groundhook",
    "add_controller",
    "sh_add",
    "SH_ADD_STEP",
    "ON_OFF_STEP",
]


#: Fixed step (s) the engines use for SH-ADD: its switching function chatters
#: between its regions, and the sprung-acceleration RMS of the paper's step and
#: bump converges to 0.5 % only below about 50 us
#: (``benchmarks/engine_accuracy.py`` checks it against python-control).
SH_ADD_STEP = 3.125e-5

#: Fixed step (s) the engines use for the on-off laws (:func:`skyhook_on_off`,
#: :func:`add_controller`): at the default 1 ms their switching moves the
#: Table-3 metrics by about 0.2 % against python-control, at 0.5 ms by about
#: 0.1 % (``benchmarks/engine_accuracy.py``), within the 0.5 % goal with margin.
ON_OFF_STEP = 5e-4

_NONNEGATIVE = {"low": 0.0}
_POSITIVE = {"low": 0.0, "low_open": True}
_CURRENT_RANGES = {"i_min": _NONNEGATIVE, "i_max": _POSITIVE, "width": _NONNEGATIVE}


def _currents(i_min, i_max, width):
    i_max = check_value(i_max, "i_max", low=0.0, low_open=True)
    i_min = check_value(i_min, "i_min", low=0.0, high=i_max)
    width = check_value(width, "width", low=0.0)
    return {"i_min": i_min, "i_max": i_max, "width": width}


def _indicator(s, width, exact_on_zero=False):
    """Smooth indicator of ``s > 0``: ``(1 + tanh(s / width)) / 2``.

    Where ``width`` is 0 (it may be one value per batch column) the exact
    step, 1 at ``s = 0`` when ``exact_on_zero``. Any array namespace.
    """
    xp = namespace(s, width)
    exact = xp.where((s >= 0.0) if exact_on_zero else (s > 0.0), 1.0, 0.0)
    positive = width > 0
    smooth = 0.5 * (1.0 + xp.tanh(s / xp.where(positive, width, 1.0)))
    return xp.where(positive, smooth, exact)


def _switch(s, p, exact_on_zero=True):
    """On-off current ``i_min + (i_max - i_min) indicator(s)``."""
    return p["i_min"] + (p["i_max"] - p["i_min"]) * _indicator(s, p["width"], exact_on_zero)


# The laws ``law(signals, parameters)`` are module-level functions, so that a
# controller block pickles (a saved loop, a loop shipped to a dask worker).

def _constant_law(s, p):
    return p["current"]


def _skyhook_on_off_law(s, p):
    return _switch(s["v_s"] * s["v_rel"], p)


def _skyhook_law(s, p):
    return p["c_sky"] * s["v_s"] * _indicator(s["v_s"] * s["v_rel"], p["width"])


def _groundhook_law(s, p):
    return -p["c_ground"] * s["v_us"] * _indicator(-s["v_us"] * s["v_rel"], p["width"])


def _hybrid_law(s, p):
    sky = s["v_s"] * _indicator(s["v_s"] * s["v_rel"], p["width"])
    ground = -s["v_us"] * _indicator(-s["v_us"] * s["v_rel"], p["width"])
    return p["gain"] * (p["alpha"] * sky + (1.0 - p["alpha"]) * ground)


def _add_law(s, p):
    return _switch(s["a_s"] * s["v_rel"], p, exact_on_zero=False)


def _sh_add_law(s, p):
    # Weight of the skyhook region, a smooth step on a_s^2 - alpha^2 v_s^2
    # (exact region switch for width 0).
    region = p["alpha"] ** 2 * s["v_s"] ** 2 - s["a_s"] ** 2
    sky = _indicator(region, p["width"] * p["alpha"], exact_on_zero=True)
    function = (sky * p["alpha"] * s["v_s"] + (1.0 - sky) * s["a_s"]) * s["v_rel"]
    return _switch(function, p, exact_on_zero=False)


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
    return static_controller(_constant_law, [], "i_cmd", {"current": current},
                             name, factory=constant_current,
                             arguments={"current": current, "i_max": i_max},
                             ranges={"current": {"low": 0.0, "high": i_max}})


def skyhook_on_off(i_max=2.0, i_min=0.0, width=1e-3, name="controller"):
    """On-off skyhook (Karnopp 1974): ``i_max`` if ``v_s v_rel >= 0`` else ``i_min``.

    Parameters
    ----------
    i_max, i_min : float, optional
        Currents (A) of the "hard" and "soft" states; 2 and 0 by default.
    width : float, optional
        Switching width on ``v_s v_rel`` (m^2/s^2), >= 0; default 1e-3.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_rel``; output ``i_cmd``.
    """
    return static_controller(_skyhook_on_off_law, ["v_s", "v_rel"], "i_cmd",
                             _currents(i_min, i_max, width), name, factory=skyhook_on_off,
                             ranges=_CURRENT_RANGES,
                             arguments={"i_max": i_max, "i_min": i_min, "width": width},
                             max_step=ON_OFF_STEP)


def skyhook(c_sky=3000.0, width=1e-3, name="controller"):
    """Continuous (clipped) skyhook: ``F = c_sky v_s`` when ``v_s v_rel > 0``, else 0.

    Parameters
    ----------
    c_sky : float, optional
        Skyhook damping (N s/m), >= 0; default 3000.
    width : float, optional
        Width (m^2/s^2) of the smooth indicator of ``v_s v_rel > 0``, >= 0;
        default 1e-3 (see the module notes).
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_rel``; output ``F_desired``; parameter
        ``{name}_c_sky``.
    """
    c_sky = check_value(c_sky, "c_sky", low=0.0)
    width = check_value(width, "width", low=0.0)

    return static_controller(_skyhook_law, ["v_s", "v_rel"], "F_desired",
                             {"c_sky": c_sky, "width": width}, name, factory=skyhook,
                             arguments={"c_sky": c_sky, "width": width},
                             ranges={"c_sky": _NONNEGATIVE, "width": _NONNEGATIVE})


def groundhook(c_ground=1500.0, width=1e-3, name="controller"):
    """Groundhook: ``F = -c_ground v_us`` when ``-v_us v_rel > 0``, else 0.

    The ideal groundhook damper pushes the wheel with ``-c_ground v_us``;
    the damper acts as ``+F_MR`` on the wheel.

    Parameters
    ----------
    c_ground : float, optional
        Groundhook damping (N s/m), >= 0; default 1500.
    width : float, optional
        Width (m^2/s^2) of the smooth indicator of ``-v_us v_rel > 0``.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_us``, ``v_rel``; output ``F_desired``.
    """
    c_ground = check_value(c_ground, "c_ground", low=0.0)
    width = check_value(width, "width", low=0.0)

    return static_controller(_groundhook_law, ["v_us", "v_rel"], "F_desired",
                             {"c_ground": c_ground, "width": width}, name, factory=groundhook,
                             arguments={"c_ground": c_ground, "width": width},
                             ranges={"c_ground": _NONNEGATIVE, "width": _NONNEGATIVE})


def hybrid_skyhook_groundhook(gain=3000.0, alpha=0.7, width=1e-3, name="controller"):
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
    width : float, optional
        Width (m^2/s^2) of the smooth indicators, >= 0; default 1e-3.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_s``, ``v_us``, ``v_rel``; output ``F_desired``.
    """
    gain = check_value(gain, "gain", low=0.0)
    alpha = check_value(alpha, "alpha", low=0.0, high=1.0)
    width = check_value(width, "width", low=0.0)

    arguments = {"gain": gain, "alpha": alpha, "width": width}
    return static_controller(_hybrid_law, ["v_s", "v_us", "v_rel"], "F_desired", arguments, name,
                             factory=hybrid_skyhook_groundhook, arguments=arguments,
                             ranges={"gain": _NONNEGATIVE, "alpha": {"low": 0.0, "high": 1.0},
                                     "width": _NONNEGATIVE})


def add_controller(i_max=2.0, i_min=0.0, width=1e-3, name="controller"):
    """Acceleration-driven damper, ADD (Savaresi et al. 2005).

    ``i_max`` if ``a_s v_rel > 0`` else ``i_min``: optimal for body
    acceleration without road preview. ``a_s`` is read through the sensor
    filter of the closed loop.

    Savaresi's damper force on the body is ``-c v_rel`` with
    ``c = c_max`` if ``a_s v_rel > 0``: it opposes the body acceleration.
    The plant's ``F_MR`` acts as ``-F_MR`` on the body and grows with the
    current, so the rule reads the same here (the reversed rule is about
    three times worse than the passive car on an ISO C road).

    Parameters
    ----------
    i_max, i_min : float, optional
        Currents (A); 2 and 0 by default.
    width : float, optional
        Switching width on ``a_s v_rel`` (m^2/s^3), >= 0; default 1e-3. Keep
        it well below the typical ``|a_s v_rel|`` of the road (see the
        module notes): a wide switch holds the current near its middle.
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``a_s``, ``v_rel``; output ``i_cmd``.
    """
    return static_controller(_add_law, ["a_s", "v_rel"], "i_cmd", _currents(i_min, i_max, width),
                             name, factory=add_controller, ranges=_CURRENT_RANGES,
                             arguments={"i_max": i_max, "i_min": i_min, "width": width},
                             max_step=ON_OFF_STEP)


def sh_add(alpha=2 * np.pi * 1.5, i_max=2.0, i_min=0.0, width=1e-3, name="controller"):
    """Mixed skyhook-ADD (Savaresi & Spelta 2007).

    Skyhook (``v_s v_rel > 0``) where ``a_s^2 - alpha^2 v_s^2 <= 0``, i.e.
    where the body motion is dominated by low frequencies, ADD
    (``a_s v_rel > 0``) elsewhere; on-off current.

    Parameters
    ----------
    alpha : float, optional
        Crossover frequency (rad/s), > 0; default 2 pi 1.5 (just below the
        body mode).
    i_max, i_min : float, optional
        Currents (A); 2 and 0 by default.
    width : float, optional
        Switching width (m^2/s^3), >= 0, applied to ``alpha v_s v_rel`` in
        the skyhook region and to ``a_s v_rel`` in the ADD region (both in
        the same unit); the regions blend over ``alpha width`` of
        ``alpha^2 v_s^2 - a_s^2``. Default 1e-3 (see :func:`add_controller`).
    name : str, optional
        Block name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``a_s``, ``v_s``, ``v_rel``; output ``i_cmd``.
    """
    alpha = check_value(alpha, "alpha", low=0.0, low_open=True)

    return static_controller(_sh_add_law, ["a_s", "v_s", "v_rel"], "i_cmd",
                             {"alpha": alpha, **_currents(i_min, i_max, width)}, name,
                             factory=sh_add, ranges={"alpha": _POSITIVE, **_CURRENT_RANGES},
                             max_step=SH_ADD_STEP,
                             arguments={"alpha": alpha, "i_max": i_max, "i_min": i_min,
                                        "width": width})

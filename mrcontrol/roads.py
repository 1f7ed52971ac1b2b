"""Road profiles as vectorised callables of time.

A road is an object ``road(t) -> height`` (m) that accepts scalars or arrays
of time (s) and also tells the simulator where its profile is not smooth
(:attr:`Road.breakpoints`) and the time scale of its features
(:attr:`Road.max_step`). :func:`mrcontrol.simulate` integrates each smooth
piece separately, so that no step or bump is ever stepped over.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Road", "step", "bump", "check_road"]


def _finite(value, name, *, positive=False, nonnegative=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value


class Road:
    """Base class of road profiles.

    Subclasses implement :meth:`height` for arrays of time and set
    :attr:`breakpoints` and :attr:`max_step`.

    Attributes
    ----------
    breakpoints : tuple of float
        Times (s) where the profile or its slope is discontinuous.
    max_step : float or None
        Largest solver step (s) that resolves the profile's features; ``inf``
        when the profile is piecewise constant, ``None`` when unknown (a
        plain callable), in which case the simulator uses its output period.
    """

    breakpoints: tuple = ()
    max_step: float = math.inf

    def height(self, t):
        """Road height (m) at times ``t`` (s), an array of any shape."""
        raise NotImplementedError

    def __call__(self, t):
        """Road height (m) at time(s) ``t`` (s); a scalar for a scalar."""
        t_arr = np.asarray(t, dtype=float)
        out = self.height(t_arr)
        return float(out) if t_arr.ndim == 0 else out


class _Step(Road):
    def __init__(self, height, t0):
        self.step_height = _finite(height, "height")
        self.t0 = _finite(t0, "t0", nonnegative=True)
        self.breakpoints = (self.t0,)

    def height(self, t):
        return np.where(t >= self.t0, self.step_height, 0.0)

    def __repr__(self):
        return f"step(height={self.step_height!r}, t0={self.t0!r})"


class _Bump(Road):
    def __init__(self, height, length, speed, t0):
        self.bump_height = _finite(height, "height")
        self.length = _finite(length, "length", positive=True)
        self.speed = _finite(speed, "speed", positive=True)
        self.t0 = _finite(t0, "t0", nonnegative=True)
        self.duration = self.length / self.speed
        self.breakpoints = (self.t0, self.t0 + self.duration)
        # 40 steps per bump keep the haversine's curvature resolved.
        self.max_step = self.duration / 40.0

    def height(self, t):
        phase = (t - self.t0) / self.duration
        inside = (phase >= 0.0) & (phase <= 1.0)
        return np.where(
            inside, 0.5 * self.bump_height * (1.0 - np.cos(2.0 * np.pi * phase)), 0.0)

    def __repr__(self):
        return (f"bump(height={self.bump_height!r}, length={self.length!r}, "
                f"speed={self.speed!r}, t0={self.t0!r})")


def step(height=0.1, t0=0.5):
    """Step road: ``height`` for ``t >= t0``, zero before.

    Parameters
    ----------
    height : float, optional
        Step height (m), default 0.1 (the paper's step, see the docs).
    t0 : float, optional
        Time of the step (s), default 0.5; must be >= 0.

    Returns
    -------
    Road
        Vectorised callable with ``breakpoints == (t0,)``.

    Examples
    --------
    >>> from mrcontrol import step
    >>> road = step(0.1, t0=0.5)
    >>> road([0.0, 0.5, 1.0])
    array([0. , 0.1, 0.1])
    """
    return _Step(height, t0)


def bump(height=0.1, length=2.0, speed=10.0, t0=0.5):
    """Haversine bump ``h/2 (1 - cos(2 pi V (t - t0) / L))`` for ``L/V`` seconds.

    Parameters
    ----------
    height : float, optional
        Bump height (m), default 0.1; a negative value makes a pothole.
    length : float, optional
        Bump length along the road (m), default 2.0; > 0.
    speed : float, optional
        Vehicle speed (m/s), default 10.0; > 0.
    t0 : float, optional
        Time the tyre reaches the bump (s), default 0.5; >= 0.

    Returns
    -------
    Road
        Vectorised callable with ``breakpoints == (t0, t0 + length/speed)``.

    Examples
    --------
    >>> from mrcontrol import bump
    >>> road = bump(0.05, length=1.0, speed=10.0, t0=0.0)
    >>> round(road(0.05), 6)
    0.05
    """
    return _Bump(height, length, speed, t0)


def check_road(road, argument="road"):
    """Check that ``road`` is a callable of time, and return it as a :class:`Road`.

    A plain callable ``f(t)`` is accepted and wrapped (without breakpoints).

    Parameters
    ----------
    road : Road or callable
        The road profile.
    argument : str, optional
        Argument name used in error messages.

    Returns
    -------
    Road

    Raises
    ------
    TypeError
        If ``road`` is not callable.
    """
    if isinstance(road, Road):
        return road
    if not callable(road):
        raise TypeError(
            f"{argument} must be a Road (e.g. mrcontrol.step(), mrcontrol.bump()) "
            f"or a callable of time, got {type(road).__name__}")
    return _CallableRoad(road)


class _CallableRoad(Road):
    max_step = None     # nothing is known of its features

    def __init__(self, function):
        self.function = function

    def height(self, t):
        try:
            out = np.asarray(self.function(t), dtype=float)
            return np.broadcast_to(out, t.shape).copy()
        except (TypeError, ValueError):
            # A scalar-only function (e.g. one with ``if t > t0``).
            return np.vectorize(self.function, otypes=[float])(t)

    def __repr__(self):
        return f"Road({self.function!r})"

"""Road profiles as vectorised callables of time.

A road is an object ``road(t) -> height`` (m) that accepts scalars or arrays
of time (s) and also tells the simulator where its profile is not smooth
(:attr:`Road.breakpoints`) and the time scale of its features
(:attr:`Road.max_step`). :func:`mrcontrol.simulate` integrates each smooth
piece separately, so that no step or bump is ever stepped over.

Every road is a plain, picklable object (no closures), so that it can be
sent to worker processes. Roads defined in space (random roads of ISO 8608
classes, measured profiles) are in :mod:`mrcontrol.roads.iso8608`.
"""

from __future__ import annotations

import math

import numpy as np

from ..blocks.checks import at_most, choice, integer, positive, real

__all__ = ["Road", "step", "bump", "bump_train", "pothole", "sine_road", "chirp_road",
           "check_road"]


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
        """Road height (m) at time(s) ``t`` (s); a scalar for a scalar.

        Raises
        ------
        ValueError
            If a time is not finite (NaN or infinite).
        """
        try:
            t_arr = np.asarray(t, dtype=float)
        except OverflowError:
            raise ValueError("t must be finite times (s), got an int beyond floats") from None
        bad = ~np.isfinite(t_arr)
        if bad.any():
            raise ValueError(f"t must be finite times (s), got {float(t_arr[bad].flat[0])!r}")
        out = self.height(t_arr)
        return float(out) if t_arr.ndim == 0 else out


def _repr(name, **fields):
    return f"{name}({', '.join(f'{k}={v!r}' for k, v in fields.items())})"


#: Highest frequency (Hz) of a sine or chirp road: far above any mode of a
#: car, and low enough that ``2 pi f t`` stays a finite phase.
MAX_FREQUENCY = 1e6

#: Most bumps of a bump train (each one adds two breakpoints to a simulation).
MAX_BUMPS = 100_000


def _finite_times(times, arguments):
    """``times`` (s) if all finite; else a ``ValueError`` naming the arguments."""
    if not all(math.isfinite(t) for t in times):
        raise ValueError(f"{arguments} put the road's features beyond any finite time; "
                         "choose values of ordinary magnitude")
    return times


def _turns(x):
    """Phase ``x`` (cycles, finite) reduced exactly to ``(-1, 1)``: ``2 pi x`` stays finite."""
    return np.fmod(x, 1.0)


def _resolvable(duration, arguments):
    """``duration`` (s) if a double resolves it (>= the smallest normal); else a ``ValueError``."""
    if not duration >= np.finfo(float).tiny:
        raise ValueError(f"{arguments} give the road a feature of {duration:.3g} s, too short "
                         "to resolve in double precision; choose values of ordinary magnitude")
    return duration


class _Step(Road):
    def __init__(self, height, t0):
        self.step_height = real(height, "height")
        self.t0 = real(t0, "t0", low=0.0)
        self.breakpoints = (self.t0,)

    def height(self, t):
        return np.where(t >= self.t0, self.step_height, 0.0)

    def __repr__(self):
        return _repr("step", height=self.step_height, t0=self.t0)


class _Bumps(Road):
    """``count`` haversine bumps of length ``length``, one every ``spacing`` metres."""

    def __init__(self, height, length, speed, t0, count=1, spacing=None):
        self.bump_height = real(height, "height")
        self.length = positive(length, "length")
        self.speed = positive(speed, "speed")
        self.t0 = real(t0, "t0", low=0.0)
        self.count = count
        self.spacing = self.length if spacing is None else real(
            spacing, f"spacing (at least the length, {self.length:g} m)")
        if self.spacing < self.length:
            raise ValueError(f"spacing must be >= {self.length:g} (the length), got {spacing!r}")
        self.duration = _resolvable(self.length / self.speed, "length and speed")
        self.period = self.spacing / self.speed      # >= duration
        with np.errstate(over="ignore", invalid="ignore"):
            starts = self.t0 + np.arange(count) * self.period
        self.breakpoints = _finite_times(
            tuple(sorted({float(v) for v in (*starts, *(starts + self.duration))})),
            "length, speed, spacing and t0")
        # 40 steps per bump keep the haversine's curvature resolved.
        self.max_step = _resolvable(self.duration / 40.0, "length and speed")

    def height(self, t):
        end = self.breakpoints[-1]      # in time, on times clipped to the train: no overflow
        tau = np.clip(t, self.t0, end) - self.t0
        index = np.floor(tau / self.period)
        phase = np.clip((tau - index * self.period) / self.duration, 0.0, None)
        inside = (t >= self.t0) & (t <= end) & (index < self.count) & (phase <= 1.0)
        return np.where(
            inside, 0.5 * self.bump_height * (1.0 - np.cos(2.0 * np.pi * phase)), 0.0)

    def __repr__(self):
        fields = {"height": self.bump_height, "length": self.length, "speed": self.speed,
                  "t0": self.t0}
        if self.count == 1:
            return _repr("bump", **fields)
        return _repr("bump_train", **fields, spacing=self.spacing, count=self.count)


class _Pothole(Road):
    def __init__(self, depth, length, speed, t0, edge):
        self.depth = positive(depth, "depth")
        self.length = positive(length, "length")
        self.speed = positive(speed, "speed")
        self.t0 = real(t0, "t0", low=0.0)
        self.edge = real(edge, "edge", low=0.0, high=self.length / 2)
        self.duration = _resolvable(self.length / self.speed, "length and speed")
        marks = (0.0, self.edge, self.length - self.edge, self.length)
        self.breakpoints = _finite_times(tuple(sorted({self.t0 + m / self.speed for m in marks})),
                                         "length, speed and t0")
        # Ten steps per rim; the simulator also cuts the run at every rim.
        self.max_step = (_resolvable(self.edge / self.speed / 10.0, "edge and speed")
                         if self.edge > 0 else math.inf)

    def height(self, t):
        end = self.t0 + self.duration   # s: fraction of the length, on clipped times
        s = (np.clip(t, self.t0, end) - self.t0) / self.duration
        rim = np.clip(np.minimum(s, 1.0 - s), 0.0, None)    # to the nearer rim; ramp: 1 inside
        edge = self.edge / self.length
        ramp = np.minimum(rim, edge) / edge if edge > 0 else np.ones_like(rim)
        inside = (t > self.t0) & (t < end) & (s > 0.0) & (s < 1.0)
        return np.where(inside, -0.5 * self.depth * (1.0 - np.cos(np.pi * ramp)), 0.0)

    def __repr__(self):
        return _repr("pothole", depth=self.depth, length=self.length, speed=self.speed,
                     t0=self.t0, edge=self.edge)


class _Sine(Road):
    def __init__(self, amplitude, frequency, t0, cycles):
        self.amplitude = real(amplitude, "amplitude")
        self.frequency = at_most(positive(frequency, "frequency"), MAX_FREQUENCY,
                                  "frequency")
        self.t0 = real(t0, "t0", low=0.0)
        self.cycles = None if cycles is None else positive(cycles, "cycles")
        self.end = math.inf if cycles is None else self.t0 + self.cycles / self.frequency
        self.breakpoints = (self.t0,) if cycles is None else _finite_times(
            (self.t0, self.end), "cycles, frequency and t0")
        self.max_step = 1.0 / (20.0 * self.frequency)

    def height(self, t):
        inside = (t >= self.t0) & (t <= self.end)
        tau = np.clip(t, self.t0, self.end) - self.t0
        with np.errstate(over="ignore"):     # f tau beyond the doubles: tau by periods first
            cycles = self.frequency * tau
        cycles = np.where(np.isfinite(cycles), cycles,
                          self.frequency * np.fmod(tau, 1.0 / self.frequency))
        return np.where(inside, self.amplitude * np.sin(2.0 * np.pi * _turns(cycles)), 0.0)

    def __repr__(self):
        return _repr("sine_road", amplitude=self.amplitude, frequency=self.frequency,
                     t0=self.t0, cycles=self.cycles)


class _Chirp(Road):
    def __init__(self, amplitude, f_start, f_end, duration, t0, method):
        self.amplitude = real(amplitude, "amplitude")
        self.f_start = at_most(positive(f_start, "f_start"), MAX_FREQUENCY, "f_start")
        self.f_end = at_most(positive(f_end, "f_end"), MAX_FREQUENCY, "f_end")
        self.duration = positive(duration, "duration")
        self.t0 = real(t0, "t0", low=0.0)
        self.method = choice(method, "method", ("linear", "logarithmic"))
        self.breakpoints = _finite_times((self.t0, self.t0 + self.duration), "duration and t0")
        f_max = max(self.f_start, self.f_end)
        _finite_times((2.0 * np.pi * f_max * self.duration,), "f_start, f_end and duration")
        self.max_step = 1.0 / (20.0 * f_max)

    def cycles(self, tau):
        """Phase (cycles) at ``tau`` in ``[0, duration]`` s, :func:`scipy.signal.chirp`'s.

        No intermediate overflows: the phase is at most ``max(f) * duration``.
        """
        f0, s = self.f_start, tau / self.duration
        if self.method == "linear":
            return tau * (f0 + 0.5 * (self.f_end - f0) * s)
        rate = math.log(self.f_end) - math.log(f0)     # log of the frequency ratio
        if rate == 0.0:
            return f0 * tau
        x = rate * s
        # f(s) - f0, with f(s) = f0 exp(x) <= max(f_start, f_end); expm1 where x is small.
        rise = np.where(x <= 1.0, f0 * np.expm1(np.minimum(x, 1.0)),
                        np.exp(math.log(f0) + np.maximum(x, 1.0)) - f0)
        return self.duration * rise / rate

    def height(self, t):
        inside = (t >= self.t0) & (t <= self.t0 + self.duration)
        tau = np.clip(np.clip(t, self.t0, None) - self.t0, 0.0, self.duration)
        # A sine that starts at zero (scipy's chirp with phi = -90 degrees).
        wave = np.sin(2.0 * np.pi * _turns(self.cycles(tau)))
        return np.where(inside, self.amplitude * wave, 0.0)

    def __repr__(self):
        return _repr("chirp_road", amplitude=self.amplitude, f_start=self.f_start,
                     f_end=self.f_end, duration=self.duration, t0=self.t0, method=self.method)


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
    return _Bumps(height, length, speed, t0)


def bump_train(height=0.05, length=1.0, speed=10.0, spacing=5.0, count=5, t0=0.5):
    """A train of ``count`` haversine bumps, one every ``spacing`` metres.

    Parameters
    ----------
    height : float, optional
        Height of each bump (m), default 0.05; negative for dips.
    length : float, optional
        Length of each bump (m), default 1.0; > 0.
    speed : float, optional
        Vehicle speed (m/s), default 10.0; > 0.
    spacing : float, optional
        Distance from the start of one bump to the next (m), default 5.0;
        >= ``length`` (equal: the bumps follow each other without a gap).
    count : int, optional
        Number of bumps, default 5; 1 to 100 000 (:data:`MAX_BUMPS`).
    t0 : float, optional
        Time the tyre reaches the first bump (s), default 0.5; >= 0.

    Returns
    -------
    Road
        Breakpoints at the start and end of every bump.

    Raises
    ------
    ValueError
        If a value is out of its range (the message names it).
    TypeError
        If a value is not a number (``count``: not an integer).

    Examples
    --------
    >>> from mrcontrol.roads import bump_train
    >>> road = bump_train(0.02, length=1.0, speed=10.0, spacing=2.0, count=3, t0=0.0)
    >>> [round(road(t), 6) for t in (0.05, 0.15, 0.25, 0.45)]
    [0.02, 0.0, 0.02, 0.02]
    """
    return _Bumps(height, length, speed, t0,
                  count=at_most(integer(count, "count", low=1), MAX_BUMPS, "count"),
                  spacing=spacing)


def pothole(depth=0.05, length=0.5, speed=10.0, t0=0.5, edge=0.05):
    """A pothole: the road drops by ``depth`` over ``length`` metres.

    The rims are half-cosine ramps ``edge`` metres long (``edge = 0`` gives a
    sharp-edged, rectangular hole, with steps in the profile), the bottom is
    flat.

    Parameters
    ----------
    depth : float, optional
        Depth below the road (m), default 0.05; > 0.
    length : float, optional
        Length of the hole along the road, rims included (m), default 0.5;
        > 0.
    speed : float, optional
        Vehicle speed (m/s), default 10.0; > 0.
    t0 : float, optional
        Time the tyre reaches the hole (s), default 0.5; >= 0.
    edge : float, optional
        Length of each rim's ramp (m), default 0.05; in ``[0, length/2]``.

    Returns
    -------
    Road
        Breakpoints at the rims' ends.

    Raises
    ------
    ValueError
        If a value is out of its range (the message names it).
    TypeError
        If a value is not a number.

    Examples
    --------
    >>> from mrcontrol import pothole
    >>> road = pothole(0.04, length=0.5, speed=10.0, t0=0.0, edge=0.1)
    >>> round(road(0.025), 6), round(road(0.005), 6)
    (-0.04, -0.02)
    """
    return _Pothole(depth, length, speed, t0, edge)


def sine_road(amplitude=0.01, frequency=1.0, t0=0.0, cycles=None):
    """Sinusoidal road ``A sin(2 pi f (t - t0))`` from ``t0`` on.

    A road wave of wavelength ``L`` crossed at speed ``V`` has
    ``frequency = V / L``.

    Parameters
    ----------
    amplitude : float, optional
        Amplitude ``A`` (m), default 0.01.
    frequency : float, optional
        Frequency ``f`` (Hz), default 1.0; in (0, 1e6] (:data:`MAX_FREQUENCY`).
    t0 : float, optional
        Start time (s), default 0; >= 0. The road is flat before.
    cycles : float, optional
        Number of periods, after which the road is flat again; endless by
        default.

    Returns
    -------
    Road
        Breakpoints at the start (and end); step limit a 20th of a period.

    Raises
    ------
    ValueError
        If a value is out of its range (the message names it).
    TypeError
        If a value is not a number.

    Examples
    --------
    >>> from mrcontrol import sine_road
    >>> road = sine_road(0.01, frequency=2.0)
    >>> round(road(0.125), 6)
    0.01
    """
    return _Sine(amplitude, frequency, t0, cycles)


def chirp_road(amplitude=0.01, f_start=0.5, f_end=20.0, duration=20.0, t0=0.0,
               method="logarithmic"):
    """Swept-sine road: frequency from ``f_start`` to ``f_end`` over ``duration``.

    ``A sin(phase(t - t0))`` with the phase of :func:`scipy.signal.chirp`,
    the instantaneous frequency rising linearly or geometrically in time;
    flat before ``t0`` and after ``t0 + duration``.

    Parameters
    ----------
    amplitude : float, optional
        Amplitude (m), default 0.01.
    f_start, f_end : float, optional
        Start and end frequencies (Hz), in (0, 1e6]; default 0.5 and 20.
    duration : float, optional
        Length of the sweep (s), default 20; > 0.
    t0 : float, optional
        Start time (s), default 0; >= 0.
    method : {"logarithmic", "linear"}, optional
        Frequency law; default ``"logarithmic"`` (equal time per octave).

    Returns
    -------
    Road
        Step limit a 20th of the period at the highest frequency.

    Raises
    ------
    ValueError
        If a value is out of its range or ``method`` is unknown.
    TypeError
        If a value is not a number.
    """
    return _Chirp(amplitude, f_start, f_end, duration, t0, method)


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
            out = np.broadcast_to(np.asarray(self.function(t), dtype=float), t.shape).copy()
        except (TypeError, ValueError):
            # A scalar-only function (e.g. one with ``if t > t0``).
            try:
                out = np.vectorize(self.function, otypes=[float])(t)
            except (TypeError, ValueError) as error:
                raise ValueError(f"road {self.function!r} must return one real height (m) "
                                 f"per time: {error}") from None
        bad = ~np.isfinite(out)
        if bad.any():
            raise ValueError(f"road {self.function!r} returned a non-finite height at t = "
                             f"{float(np.broadcast_to(t, out.shape)[bad][0]):.6g} s")
        return out

    def __repr__(self):
        return f"Road({self.function!r})"

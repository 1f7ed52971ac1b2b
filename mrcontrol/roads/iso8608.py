"""Roads defined in space: ISO 8608 random roads and measured profiles.

ISO 8608 describes road roughness by the one-sided displacement PSD::

    G_d(n) = G_d(n0) (n / n0)^(-w),   n0 = 0.1 cycles/m,  w = 2

with ``G_d(n0)`` the class's geometric mean (:data:`ISO8608_CLASSES`). A
random road of a class is a sum of harmonics with random phases on the
frequencies ``n_k = k / L`` of a road of length ``L`` (see
:func:`iso8608_road`), so the profile is periodic in ``L``. Driven at speed
``V``, the spatial frequency ``n`` is met at ``f = V n`` and the road's PSD in
time is ``G_d(f / V) / V``; for ``w = 2`` its velocity PSD is white.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft

from ..blocks.checks import at_most, choice, integer, positive, real, real_array
from .profiles import Road

__all__ = ["ISO8608_CLASSES", "ISO8608_N0", "iso8608_psd", "iso8608_road", "measured_road"]

#: ISO 8608 road classes: geometric mean of ``G_d(n0)`` (m^3) per class; the
#: class limits are half and twice these values.
ISO8608_CLASSES = {name: 16e-6 * 4.0**i for i, name in enumerate("ABCDEFGH")}

#: Reference spatial frequency of ISO 8608 (cycles/m).
ISO8608_N0 = 0.1

#: Grid points per shortest wavelength of the generated profile (linear
#: interpolation between them attenuates the PSD at ``n_max`` by < 1.3 %).
_POINTS_PER_WAVELENGTH = 16

#: A distance (m) far beyond any road, yet far within the float range.
_FAR = 1e300


class _Profile(Road):
    """Heights on a distance grid driven at ``speed``, linearly interpolated.

    ``x(t) = distance[0] + speed * t``; outside the grid the end heights are
    held, or the profile repeats when :attr:`period` is set.
    """

    period = None

    def _grid(self):
        return self.distance, self.heights

    def height(self, t):
        distance, heights = self._grid()
        # Beyond |t| = limit, speed * t could leave the float range: a held end
        # height is the same anywhere out there, and a period reduces the time first.
        limit = _FAR / self.speed
        if self.period is None:
            t = np.clip(t, -limit, limit)
        elif np.any(np.abs(t) > limit):
            t = np.mod(t, self.period / self.speed)
        x = self.speed * t
        if self.period is not None:
            x = np.mod(x, self.period)
        return np.interp(x + distance[0], distance, heights)


class _Measured(_Profile):
    def __init__(self, distance, height, speed):
        self.distance = real_array(distance, "distance")
        self.heights = real_array(height, "height")
        self.speed = positive(speed, "speed")
        if self.distance.ndim != 1 or self.distance.size < 2:
            raise ValueError("distance must be a 1-D array of at least two samples")
        if self.heights.shape != self.distance.shape:
            raise ValueError(
                f"height must have the shape of distance {self.distance.shape}, "
                f"got {self.heights.shape}")
        steps = np.diff(self.distance)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0)) + 1
            here, before = float(self.distance[i]), float(self.distance[i - 1])
            raise ValueError(
                f"distance must be strictly increasing; distance[{i}] = {here!r} "
                f"follows {before!r}")
        # The profile's slope changes at every sample: resolve the typical spacing.
        self.max_step = float(np.median(steps)) / self.speed

    def __repr__(self):
        return (f"measured_road(<{self.distance.size} samples over "
                f"{self.distance[-1] - self.distance[0]:g} m>, speed={self.speed!r})")


def _road_class(road_class):
    name = road_class.upper() if isinstance(road_class, str) else road_class
    return choice(name, "road_class", tuple(ISO8608_CLASSES))


def _band_integral(low, high, road_class, waviness):
    """Integral of ``G_d`` over ``[low, high]`` (cycles/m), element-wise."""
    scale = ISO8608_CLASSES[road_class] * ISO8608_N0**waviness
    if waviness == 1.0:
        return scale * np.log(high / low)
    return scale * (high ** (1.0 - waviness) - low ** (1.0 - waviness)) / (1.0 - waviness)


def iso8608_psd(road_class, n=None, *, waviness=2.0):
    """ISO 8608 displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-w`` (one-sided, m^3).

    The class comes first, as in :func:`iso8608_road`. A call in the
    former order ``iso8608_psd(n, road_class)`` is a ``TypeError`` that
    says so, never a silently wrong value.

    Parameters
    ----------
    road_class : {"A", "B", "C", "D", "E", "F", "G", "H"}
        Road class (geometric mean of the class, :data:`ISO8608_CLASSES`).
    n : float or array_like
        Spatial frequency (cycles/m), > 0.
    waviness : float, optional
        Exponent ``w``, default 2 (the standard's).

    Returns
    -------
    float or numpy.ndarray
        ``G_d(n)`` in m^2/(cycles/m) = m^3.

    Raises
    ------
    ValueError
        If the class is unknown, a frequency is not > 0, or one is so low
        that ``G_d(n)`` is beyond the float range (the message gives the
        lowest frequency that is not).
    TypeError
        If the arguments come in the old order (a frequency first or a
        class second), or ``n`` is missing.

    Examples
    --------
    >>> from mrcontrol.roads import iso8608_psd
    >>> iso8608_psd("C", 0.1)
    0.000256
    """
    if not isinstance(road_class, str) or isinstance(n, str):
        raise TypeError(
            "iso8608_psd takes the road class first, as iso8608_road does: "
            "iso8608_psd(road_class, n), e.g. iso8608_psd('C', 0.1), not the former order "
            f"iso8608_psd(n, road_class); got a {type(road_class).__name__} first and a "
            f"{type(n).__name__} second")
    if n is None:
        raise TypeError("n (the spatial frequency, cycles/m) is required: "
                        "iso8608_psd(road_class, n)")
    road_class = _road_class(road_class)
    waviness = positive(waviness, "waviness")
    n_arr = real_array(n, "n", low=0.0, low_open=True)
    level = ISO8608_CLASSES[road_class]
    with np.errstate(over="ignore"):
        out = level * (n_arr / ISO8608_N0) ** -waviness
        if not np.all(np.isfinite(out)):     # one power: inf only where G_d itself is
            out = (n_arr / ISO8608_N0 * level ** (-1.0 / waviness)) ** -waviness
    if not np.all(np.isfinite(out)):
        lowest = ISO8608_N0 * math.exp(
            (math.log(level) - math.log(np.finfo(float).max)) / waviness)
        raise ValueError(f"n: G_d(n) of class {road_class} with waviness {waviness:g} is beyond "
                         f"the float range below n = {lowest:.3g} cycles/m, got "
                         f"{float(np.min(n_arr)):.3g}")
    return float(out) if out.ndim == 0 else out


#: Most harmonics ``length x n_max`` of a random road (memory and time guard).
MAX_HARMONICS = 1_000_000

#: Largest speed (m/s) and waviness exponent of a random road: beyond them
#: the profile's phases and spectrum leave the float range.
MAX_SPEED = 1000.0
MAX_WAVINESS = 10.0


def _seed(seed):
    """A seed for :func:`numpy.random.default_rng`: None, an int >= 0 or a Generator."""
    if seed is None or isinstance(seed, np.random.Generator):
        return seed
    return integer(seed, "seed", low=0)


class _ISO8608(_Profile):
    def __init__(self, road_class, speed, length, seed, n_min, n_max, waviness, zero_start):
        self.road_class = _road_class(road_class)
        self.speed = at_most(positive(speed, "speed"), MAX_SPEED, "speed")
        self.length = self.period = positive(length, "length")
        self.n_max = positive(n_max, "n_max")
        self.n_min = real(n_min, "n_min", low=0.0, high=self.n_max, high_open=True)
        self.waviness = at_most(positive(waviness, "waviness"), MAX_WAVINESS, "waviness")
        if not isinstance(zero_start, bool):
            raise TypeError(f"zero_start must be True or False, got {zero_start!r}")
        if self.length * self.n_max > MAX_HARMONICS:
            raise ValueError(
                f"length x n_max = {self.length * self.n_max:.3g} harmonics, more than "
                f"{MAX_HARMONICS:g}; choose a shorter length or a lower n_max")
        self.zero_start = zero_start
        self.seed = _seed(seed)
        self._spectrum()
        self.phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, self.harmonics.size)
        # A quarter period of the shortest wave: smooth input, the error control does the rest.
        self.max_step = 1.0 / (4.0 * self.speed * self.n_max)

    def _spectrum(self):
        # Harmonic k stands for the bin [(k - 1/2) dn, (k + 1/2) dn], dn = 1/L,
        # clipped to [n_min, n_max]: its variance is G_d integrated over the bin.
        dn = 1.0 / self.length
        k = np.arange(max(1, math.floor(self.n_min / dn + 0.5)),
                      math.floor(self.n_max / dn + 0.5) + 1)
        low = np.clip((k - 0.5) * dn, self.n_min, self.n_max)
        high = np.clip((k + 0.5) * dn, self.n_min, self.n_max)
        keep = high > low
        if not keep.any():
            raise ValueError(
                f"length = {self.length:g} m holds no harmonic in [{self.n_min:g}, "
                f"{self.n_max:g}] cycles/m; make the road longer than 1/n_max")
        self.harmonics = k[keep]
        with np.errstate(over="ignore", invalid="ignore"):
            self.amplitudes = np.sqrt(2.0 * _band_integral(
                low[keep], high[keep], self.road_class, self.waviness))
        if not np.all(np.isfinite(self.amplitudes)):
            raise ValueError(
                f"the PSD of class {self.road_class} with waviness {self.waviness:g} is beyond "
                f"the float range at the road's lowest frequencies (down to {low[keep][0]:.3g} "
                "cycles/m); raise n_min, shorten the road or lower the waviness")
        self.points = scipy.fft.next_fast_len(
            int(_POINTS_PER_WAVELENGTH * self.harmonics[-1]), real=True)
        self._cache = None

    def _grid(self):
        # Built on first use and dropped from pickles (see __getstate__).
        if self._cache is None:
            spectrum = np.zeros(self.points // 2 + 1, dtype=complex)
            spectrum[self.harmonics] = 0.5 * self.points * self.amplitudes * np.exp(
                1j * self.phases)
            heights = scipy.fft.irfft(spectrum, self.points)
            if self.zero_start:
                heights -= heights[0]
            distance = np.linspace(0.0, self.length, self.points + 1)
            self._cache = distance, np.append(heights, heights[0])
        return self._cache

    def profile(self, distance):
        """Exact sum of the harmonics at ``distance`` (m), without interpolation."""
        x = np.asarray(distance, dtype=float)[..., np.newaxis]
        waves = self.amplitudes * np.cos(
            2.0 * np.pi * self.harmonics / self.length * x + self.phases)
        shift = self.amplitudes @ np.cos(self.phases) if self.zero_start else 0.0
        return waves.sum(axis=-1) - shift

    def __getstate__(self):
        # Only the parameters and the phases travel; the rest is rebuilt.
        return {k: v for k, v in self.__dict__.items()
                if k not in ("_cache", "harmonics", "amplitudes")}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._spectrum()

    def __repr__(self):
        return (f"iso8608_road({self.road_class!r}, speed={self.speed!r}, "
                f"length={self.length!r}, seed={self.seed!r})")


def iso8608_road(road_class, speed, length, seed=None, *, n_min=0.011, n_max=2.83,
                 waviness=2.0, zero_start=True):
    """Random road of an ISO 8608 class, defined in space and driven at ``speed``.

    **Method.** The classical sum of harmonics with random phases, on the
    frequencies ``n_k = k / length`` inside
    ``[n_min, n_max]``::

        h(x) = sum_k A_k cos(2 pi n_k x + phi_k),   A_k = sqrt(2 G_d(n_k) dn)

    with ``dn = 1 / length``, ``phi_k`` uniform in ``[0, 2 pi)`` from
    :func:`numpy.random.default_rng` ``(seed)``, and ``G_d`` the one-sided
    PSD (:func:`iso8608_psd`), so that each harmonic's variance
    ``A_k^2 / 2`` is its share ``G_d dn`` of the PSD (a two-sided PSD would
    need twice the power per harmonic). ``G_d(n_k) dn`` is taken exactly as
    the integral of ``G_d`` over the harmonic's bin ``n_k +/- dn/2``, which
    keeps the variance of every band exact. The profile is periodic in
    ``length`` (the road repeats beyond it).

    **Evaluation.** The harmonics are summed once by an inverse FFT on a
    grid of 16 points per shortest wavelength (built on first use, about a
    millisecond for a 400 m road), and ``road(t)`` interpolates it linearly
    at ``x = speed * t``: an array of 40,000 times costs well under a
    millisecond. :meth:`profile` evaluates the exact sum.

    Parameters
    ----------
    road_class : {"A", "B", "C", "D", "E", "F", "G", "H"}
        ISO 8608 class, by its geometric mean :data:`ISO8608_CLASSES`.
    speed : float
        Vehicle speed (m/s), in (0, 1000] (:data:`MAX_SPEED`).
    length : float
        Length of the road (m), > 0; its inverse is the frequency step;
        ``length * n_max`` (the number of harmonics) at most 1e6.
    seed : int, numpy.random.Generator or None, optional
        Seed of the phases (an int >= 0): the same seed gives the same road. ``None``
        draws fresh entropy (the road is still fixed once made).
    n_min, n_max : float, optional
        Band of spatial frequencies (cycles/m), default 0.011 to 2.83 (the
        standard's, wavelengths 91 m to 0.35 m); ``0 <= n_min < n_max``.
    waviness : float, optional
        PSD exponent ``w``, in (0, 10], default 2.
    zero_start : bool, optional
        Shift the profile so that it starts at zero height, as the car at
        rest does (default ``True``); the PSD is unchanged for ``n > 0``.

    Returns
    -------
    Road
        Smooth (no breakpoints), picklable; attributes ``road_class``,
        ``speed``, ``length``, ``seed``, ``harmonics``, ``amplitudes``,
        ``phases`` and the method ``profile(distance)``.

    Raises
    ------
    ValueError
        If the class is unknown, ``speed`` or ``length`` is not > 0, the
        band is empty or holds no harmonic of the road.
    TypeError
        If a number is not a real number.

    Examples
    --------
    >>> from mrcontrol import iso8608_road
    >>> road = iso8608_road("C", speed=20.0, length=400.0, seed=1)
    >>> road(0.0), road(2.0) == iso8608_road("C", 20.0, 400.0, seed=1)(2.0)
    (0.0, True)
    """
    return _ISO8608(road_class, speed, length, seed, n_min, n_max, waviness, zero_start)


def measured_road(distance, height, speed):
    """Road from a measured profile: heights at distances, driven at ``speed``.

    The tyre is at ``distance[0] + speed * t``; heights between samples are
    linearly interpolated, and the end heights are held before and after
    the profile. The step limit is the median sample spacing in time.

    Parameters
    ----------
    distance : array_like
        Distances along the road (m), 1-D, strictly increasing, finite.
    height : array_like
        Profile heights (m) at ``distance``, finite (no NaN).
    speed : float
        Vehicle speed (m/s), > 0.

    Returns
    -------
    Road

    Raises
    ------
    ValueError
        If ``distance`` is not strictly increasing, a value is NaN or
        infinite, the shapes differ, or ``speed`` is not > 0.
    TypeError
        If an argument is not numeric.

    Examples
    --------
    >>> from mrcontrol import measured_road
    >>> road = measured_road([0.0, 1.0, 2.0], [0.0, 0.02, 0.0], speed=10.0)
    >>> round(road(0.05), 6)
    0.01
    """
    return _Measured(distance, height, speed)

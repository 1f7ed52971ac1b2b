"""Frequency response of a (nonlinear) loop: stepped sine and random-road H1 estimates.

A semi-active car has no transfer function: its gain from the road depends on
the amplitude. Both estimators here simulate the loop and return what a test
rig would measure, as a :class:`control.FrequencyResponseData` with input
``x_r`` and the requested outputs, so that :func:`control.bode_plot` and
:func:`mrcontrol.plot_transmissibility` draw it like a linear one:

* :func:`stepped_sine_transmissibility` drives one sine per frequency (one
  scenario each, one :func:`mrcontrol.simulate_batch` call) and fits the
  fundamental harmonic over whole periods once the loop has settled;
* :func:`random_road_transmissibility` is the H1 estimate
  ``G_xy / G_xx`` of outputs against the road over random roads.
"""

from __future__ import annotations

import math
import warnings

import control
import numpy as np
import scipy.signal

from ..blocks.checks import integer, positive, real, real_array
from ..engine.batch import simulate_batch
from ..engine.guards import check_work
from ..engine.prepare import default_step
from ..metrics.basic import rms_reduction
from ..model.signals import check_signal_names
from ..roads.profiles import check_road, sine_road

__all__ = ["stepped_sine_transmissibility", "random_road_transmissibility"]

#: Integration steps and output samples per period of the highest frequency.
_STEPS_PER_PERIOD = 50
_SAMPLES_PER_PERIOD = 40
#: Largest change of the fitted gain between the last two windows before a warning.
_SETTLE_TOLERANCE = 0.01
#: Most periods in the fitting window and in the settling of a stepped sine.
_MAX_CYCLES = 1_000_000
#: A road whose mean-free RMS is below this share of its peak excites nothing.
_NO_EXCITATION = 1e-12


def _outputs(system, outputs):
    labels = getattr(system, "output_labels", None)
    if labels is None:
        raise TypeError("system must be a python-control system with a road input, e.g. "
                        f"mrcontrol.closed_loop(controller), got {type(system).__name__}")
    return check_signal_names(outputs, list(labels), "outputs")


def _frequencies(frequencies):
    f = np.atleast_1d(real_array(frequencies, "frequencies", low=0.0, low_open=True))
    if f.ndim != 1 or f.size == 0:
        raise ValueError("frequencies must be a non-empty 1-D array of frequencies (Hz)")
    if np.unique(f).size != f.size:
        raise ValueError("frequencies must be distinct")
    return np.sort(f)


def _shared_params(params, caller, per):
    """``params`` checked to hold one value per key: they apply to every scenario of ``caller``.

    An array of one value counts as that value (as in :func:`mrcontrol.simulate`).
    """
    if params is None:
        return None
    if not isinstance(params, dict):
        raise TypeError(f"params must be a dict of python-control parameters, got "
                        f"{type(params).__name__}")
    shared = {}
    for key, value in params.items():
        if isinstance(value, (list, tuple, np.ndarray)):
            if np.size(value) > 1:
                raise ValueError(
                    f"params[{key!r}] holds {np.size(value)} values, but the params of "
                    f"{caller} apply to every {per} (one system); call it once per value, "
                    "or use mrcontrol.simulate_batch for one value per scenario")
            if np.size(value) == 1:
                value = np.asarray(value).reshape(-1)[0].item()
        shared[key] = value
    return shared


def _check_cost(system, duration, step, scenarios, caller, hint):
    """Refuse a sweep that would cost too much (:func:`mrcontrol.engine.check_work`)."""
    steps = duration / step
    if not math.isfinite(steps):
        raise ValueError(f"{caller} would simulate {duration:.3g} s in steps of {step:.3g} s: "
                         f"beyond the float range; choose {hint}")
    inputs = len(getattr(system, "input_labels", ()) or ())
    check_work(steps, scenarios, getattr(system, "nstates", 1) or 1,
               step_bytes=8 * (4 + 4 * (1 + inputs)), caller=caller, hint=hint)


def _fit(time, values, frequency):
    """Complex amplitude ``a + j b`` of ``a sin + b cos`` (+ a mean), and the residual RMS."""
    w = 2.0 * np.pi * frequency
    basis = np.column_stack([np.sin(w * time), np.cos(w * time), np.ones_like(time)])
    coef, *_ = np.linalg.lstsq(basis, values.T, rcond=None)
    residual = values - (basis @ coef).T
    return coef[0] + 1j * coef[1], rms_reduction(residual)


def _frd(gains, frequencies, outputs, name):
    return control.FrequencyResponseData(
        gains.reshape(len(outputs), 1, frequencies.size), 2.0 * np.pi * frequencies,
        inputs=["x_r"], outputs=list(outputs), name=name)


def stepped_sine_transmissibility(system, frequencies, amplitude, outputs=("x_p",), *,
                                  cycles=5, settle_cycles=10, settle_time=10.0, engine=None,
                                  params=None, dt=None, step=None):
    """Steady-state gain and phase from the road, one sine per frequency.

    Every frequency ``f`` is one scenario of a single
    :func:`mrcontrol.simulate_batch` call, the road
    ``sine_road(amplitude, f)`` from rest at ``t = 0``. All scenarios share
    one duration, set by the lowest frequency ``f_min``::

        duration = max(settle_time, settle_cycles / f_min) + cycles / f_min

    so every frequency settles for at least ``settle_cycles`` of its own
    periods and ``settle_time`` seconds. Each output is then fitted, by least
    squares, with ``a sin(2 pi f t) + b cos(2 pi f t) + c`` over the last
    whole periods of ``f`` that fit in ``cycles / f_min`` (``cycles`` at
    ``f_min``, more above it). The gain is ``(a + j b) / amplitude``: its
    magnitude the ratio of the fundamental harmonics, its angle the phase
    against the road. The fit over whole periods rejects the mean and the
    higher harmonics of a nonlinear loop.

    The integration step is the engine's default (1 ms, or the finer step a
    block declares), or 1/50 of the shortest period if that is smaller, and
    the output period about 1/40 of it.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        A system with road input ``x_r``, e.g. :func:`mrcontrol.closed_loop`
        or :func:`mrcontrol.quarter_car`.
    frequencies : array_like
        Distinct frequencies (Hz), > 0; sorted in the result.
    amplitude : float
        Road amplitude (m), > 0. A nonlinear loop's gain depends on it.
    outputs : sequence of str, optional
        Outputs of ``system``; ``("x_p",)``, the seat, by default.
    cycles : int, optional
        Periods of ``f_min`` in the fitting window, in [1, 1e6]; default 5.
    settle_cycles : int, optional
        Periods of ``f_min`` left to settle first, in [0, 1e6]; default 10.
    settle_time : float, optional
        Least settling time (s), >= 0; default 10 s, in which the paper's
        passive car (slowest mode: 0.69 1/s) decays to 1e-3.
    engine : {None, "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate_batch`.
    params : dict, optional
        python-control parameters (``<block>_<name>``), one value each, for
        every frequency: one car is measured (call once per car to compare
        cars).
    dt, step : float, optional
        Output period and integration step (s), to override the choice
        above; ``dt`` a multiple of ``step``.

    Returns
    -------
    control.FrequencyResponseData
        Input ``x_r``, the outputs by name, at ``omega = 2 pi f``. Its
        attributes ``amplitude`` (m), ``duration`` (s) and ``distortion``
        (shape ``(n_outputs, n_frequencies)``: RMS of what the fit leaves,
        harmonics and transients, over the RMS of the fundamental; zero for
        a settled linear system or an output that stays zero, ``inf`` for
        one without a fundamental) describe the test.

    Raises
    ------
    ValueError
        If a frequency or the amplitude is not > 0, frequencies repeat, an
        output is not one of the system's, ``cycles``, ``settle_cycles``
        or ``settle_time`` is out of range, a value of ``params`` is an
        array of several values (they would give each frequency another
        car), or the simulation would cost more than
        :func:`mrcontrol.engine.check_work` allows (a very low frequency
        or a tiny ``step``: the message gives the cost).
    TypeError
        If ``system`` is not a python-control system or a number is not a
        real number.

    Warns
    -----
    UserWarning
        If a gain changed by more than 1 % between the fitting window and
        the one before it: the loop had not settled (raise
        ``settle_cycles`` or ``settle_time``).

    Examples
    --------
    >>> import numpy as np, mrcontrol
    >>> frd = mrcontrol.stepped_sine_transmissibility(
    ...     mrcontrol.closed_loop(None), [1.0, 4.0], 0.01, settle_time=5.0)
    >>> lin = mrcontrol.transmissibility(outputs=["x_p"], omega=frd.omega)
    >>> bool(np.allclose(frd.complex, lin.complex, rtol=1e-3))
    True
    """
    outputs = _outputs(system, outputs)
    f = _frequencies(frequencies)
    amplitude = positive(amplitude, "amplitude")
    cycles = integer(cycles, "cycles", low=1, high=_MAX_CYCLES)
    settle_cycles = integer(settle_cycles, "settle_cycles", low=0, high=_MAX_CYCLES)
    settle_time = real(settle_time, "settle_time", low=0.0)
    params = _shared_params(params, "stepped_sine_transmissibility", "frequency")
    with np.errstate(over="ignore"):         # inf for f_min ~ 1e-310 Hz: refused below
        if step is None:
            step = min(default_step(system), 1.0 / (_STEPS_PER_PERIOD * f[-1]))
            if not step > 0:
                raise ValueError(f"frequencies: the highest frequency {f[-1]:.3g} Hz needs an "
                                 "integration step below the float range")
        step = positive(step, "step")
        window = float(cycles / f[0])
        duration = max(settle_time, float(settle_cycles / f[0])) + window
    _check_cost(system, duration, step, f.size, "stepped_sine_transmissibility",
                f"a higher lowest frequency (now {f[0]:.3g} Hz), fewer cycles or "
                "settle_cycles, a shorter settle_time, a larger step or fewer frequencies")
    if dt is None:
        dt = step * max(1, math.floor(1.0 / (_SAMPLES_PER_PERIOD * f[-1] * step)))
    dt = positive(dt, "dt")
    if dt > duration:
        raise ValueError(f"dt = {dt:.3g} s (step = {step:.3g} s) is longer than the test, "
                         f"{duration:.4g} s; choose a smaller step and dt")
    duration = math.ceil(duration / dt - 1e-9) * dt
    roads = [sine_road(amplitude, fk) for fk in f]
    response = simulate_batch(system, roads, duration, params=params, engine=engine,
                              outputs=outputs, dt=dt, step=step)
    time, y = response.time, np.asarray(response.outputs).reshape(len(outputs), f.size, -1)
    end = time[-1]
    gains = np.empty((len(outputs), f.size), dtype=complex)
    distortion = np.empty((len(outputs), f.size))
    unsettled = []
    for k, fk in enumerate(f):
        span = math.floor(window * fk + 1e-9) / fk
        last = time >= end - span - 1e-9 * dt
        fundamental, residual = _fit(time[last], y[:, k, last], fk)
        gains[:, k] = fundamental / amplitude
        # RMS of the rest over that of the fundamental: 0 for an output that stays 0,
        # inf for one without a fundamental.
        level = np.abs(fundamental) / np.sqrt(2.0)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            distortion[:, k] = np.where(residual > 0, residual / level, 0.0)
        before = (time >= end - 2.0 * span - 1e-9 * dt) & (time <= end - span + 1e-9 * dt)
        if end - 2.0 * span >= -1e-9 * dt:
            previous = _fit(time[before], y[:, k, before], fk)[0] / amplitude
            with np.errstate(over="ignore"):
                change = np.abs(previous - gains[:, k]) / np.maximum(np.abs(gains[:, k]),
                                                                     1e-300)
            if np.any(change > _SETTLE_TOLERANCE):
                unsettled.append(f"{fk:g} Hz ({100 * change.max():.1f} %)")
    if unsettled:
        warnings.warn(
            f"the gain of {system.name!r} had not settled at {', '.join(unsettled)} between "
            f"the last two windows of {cycles} periods of {f[0]:g} Hz; raise settle_cycles or "
            "settle_time", UserWarning, stacklevel=2)
    frd = _frd(gains, f, outputs, f"{system.name}_stepped_sine")
    frd.amplitude, frd.duration, frd.distortion = amplitude, duration, distortion
    return frd


def random_road_transmissibility(system, roads, duration, outputs=("x_p",), *, nperseg=None,
                                 discard=1.0, engine=None, params=None, dt=1e-3,
                                 step=None):
    """H1 estimate of the gain from the road over one or several random roads.

    All roads run in one :func:`mrcontrol.simulate_batch` call. After
    ``discard`` seconds of start-up, the cross spectra of road and outputs
    and the road's auto spectrum (:func:`scipy.signal.csd` and
    :func:`scipy.signal.welch`, Hann windows, half overlap) are summed over
    the roads and divided: ``H1(f) = sum G_xy / sum G_xx``. H1 is unbiased
    by noise on the output; its resolution is ``1 / (nperseg dt)``, so a
    sharp resonance is smoothed over a few bins. For a nonlinear loop it is
    the best linear fit at the roads' level of excitation.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        A system with road input ``x_r``.
    roads : Road or sequence of Road
        Random roads, e.g. ``[iso8608_road("C", 20.0, 400.0, seed=s) for s
        in range(4)]``; any callable of time is accepted.
    duration : float
        Simulated time (s), > ``discard``.
    outputs : sequence of str, optional
        Outputs of ``system``; ``("x_p",)`` by default.
    nperseg : int, optional
        Samples per Welch segment, >= 16 and at most the kept samples; by
        default the largest power of two not above half of them.
    discard : float, optional
        Start-up time left out (s), >= 0; default 1 s.
    engine : {None, "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate_batch`.
    params : dict, optional
        python-control parameters for every scenario.
    dt, step : float, optional
        Output period and integration step (s); 1 ms and the system's
        default step (``mrcontrol.config.defaults["engine.step"]``, or the finer step a
        block declares).

    Returns
    -------
    control.FrequencyResponseData
        At the Welch frequencies above 0 (rad/s), input ``x_r``; attribute
        ``coherence`` (shape ``(n_outputs, n_frequencies)``), the ordinary
        coherence, near 1 where the estimate is good.

    Raises
    ------
    ValueError
        If an output is unknown, ``duration`` or ``discard`` is out of
        range, or ``nperseg`` does not fit the kept samples.
    TypeError
        If ``system`` is not a python-control system or a road is not
        callable.
    """
    outputs = _outputs(system, outputs)
    roads = [check_road(r, "roads") for r in
             (roads if isinstance(roads, (list, tuple)) else [roads])]
    if not roads:
        raise ValueError("roads must hold at least one road")
    duration = positive(duration, "duration")
    discard = real(discard, "discard", low=0.0, high=duration, high_open=True)
    dt = positive(dt, "dt")
    params = _shared_params(params, "random_road_transmissibility", "road")
    _check_cost(system, duration, default_step(system, dt) if step is None else
                positive(step, "step"), len(roads), "random_road_transmissibility",
                "a shorter duration, a larger dt or step, or fewer roads")
    # Refused before the simulation: a road that is zero or constant once the start-up
    # is left out has no spectrum to divide by.
    grid = np.arange(math.floor(duration / dt + 1e-9) + 1) * dt
    grid = grid[grid >= discard - 1e-9 * dt]
    if nperseg is None:
        nperseg = 2 ** max(4, math.floor(math.log2(max(grid.size // 2, 1))))
    if grid.size < 16:
        raise ValueError(f"duration - discard = {duration - discard:.4g} s holds {grid.size} "
                         f"samples of dt = {dt:g} s; the spectra need at least 16")
    nperseg = integer(nperseg, "nperseg", low=16, high=grid.size)
    _check_excitation(roads, grid)
    response = simulate_batch(system, roads, duration, params=params, engine=engine,
                              outputs=outputs, dt=dt, step=step)
    keep = response.time >= discard - 1e-9 * dt
    time = response.time[keep]
    y = np.asarray(response.outputs).reshape(len(outputs), len(roads), -1)[..., keep]
    x = np.stack([np.broadcast_to(np.asarray(road(time), dtype=float), time.shape)
                  for road in roads])
    # H1 and the coherence do not change with the signals' scale: each is divided
    # by its peak, so that no spectrum overflows (1e160 m) or underflows (1e-160 m).
    x_scale = np.max(np.abs(x))
    y_scale = np.max(np.abs(y), axis=(1, 2), keepdims=True)
    y_scale = np.where(y_scale > 0, y_scale, 1.0)
    x, y = x / x_scale, y / y_scale
    options = {"fs": 1.0 / dt, "nperseg": nperseg, "axis": -1}
    freq, gxx = scipy.signal.welch(x, **options)
    gxy = scipy.signal.csd(np.broadcast_to(x, y.shape), y, **options)[1]
    gyy = scipy.signal.welch(y, **options)[1]
    sxx, sxy, syy = gxx.sum(axis=0), gxy.sum(axis=1), gyy.sum(axis=1)
    positive_f = freq > 0
    sxx, sxy, syy, freq = sxx[positive_f], sxy[:, positive_f], syy[:, positive_f], \
        freq[positive_f]
    if not np.all(sxx > 0):
        empty = freq[~(sxx > 0)]
        raise ValueError(f"roads: the roads do not excite {empty.size} of the {freq.size} "
                         f"Welch frequencies ({empty[0]:.4g} to {empty[-1]:.4g} Hz); no gain "
                         "can be estimated there")
    with np.errstate(over="ignore"):
        gains = sxy / sxx * (y_scale[:, 0] / x_scale)
    if not np.all(np.isfinite(gains)):
        raise ValueError("the gains from the roads to the outputs overflow the float range")
    # |G_xy|^2 / (G_xx G_yy) as a product of two ratios, which cannot underflow;
    # 0 where an output has no power at a frequency.
    magnitude = np.abs(sxy)
    with np.errstate(divide="ignore", invalid="ignore"):
        coherence = np.where(syy > 0, (magnitude / sxx) * (magnitude / syy), 0.0)
    frd = _frd(gains, freq, outputs, f"{system.name}_random_road_H1")
    frd.coherence = np.minimum(coherence, 1.0)
    return frd


def _check_excitation(roads, time):
    """Refuse roads that are all zero or constant over ``time``: they excite nothing."""
    excited = False
    for road in roads:
        height = np.asarray(road(time), dtype=float)
        if not np.all(np.isfinite(height)):
            raise ValueError("roads: a road gives non-finite heights")
        peak = np.max(np.abs(height)) if height.size else 0.0
        if peak > 0:
            unit = height / peak
            excited |= bool(rms_reduction(unit - np.mean(unit)) > _NO_EXCITATION)
    if not excited:
        raise ValueError("roads: the road has no excitation (zero or constant after the "
                         "discarded start-up): its spectrum is zero and no gain from it "
                         "can be estimated; use a random road, e.g. "
                         "mrcontrol.iso8608_road('C', 20.0, 400.0, seed=0)")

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

from ..blocks.checks import integer, positive, real, real_array, sequence
from ..controllers import CONTROLLERS
from ..engine.batch import simulate_batch
from ..engine.prepare import default_step
from ..loop.closedloop import closed_loops
from ..model.signals import OUTPUT_NAMES, check_signal_names
from ..roads.profiles import check_road, sine_road
from .linear import transmissibility
from .plotting import _LINESTYLES, _gain_unit, _plot_gains, controller_color, controller_styles

__all__ = ["stepped_sine_transmissibility", "random_road_transmissibility",
           "plot_loop_transmissibility"]

#: Integration steps and output samples per period of the highest frequency.
_STEPS_PER_PERIOD = 50
_SAMPLES_PER_PERIOD = 40
#: Largest change of the fitted gain between the last two windows before a warning.
_SETTLE_TOLERANCE = 0.01
#: Measured gains with at most this many frequencies are drawn with markers.
_MARKED_POINTS = 60
#: Markers of the outputs that share an axes.
_MARKERS = ("o", "s", "^", "D")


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


def _fit(time, values, frequency):
    """Complex amplitude ``a + j b`` of ``a sin + b cos`` (+ a mean), and the residual RMS."""
    w = 2.0 * np.pi * frequency
    basis = np.column_stack([np.sin(w * time), np.cos(w * time), np.ones_like(time)])
    coef, *_ = np.linalg.lstsq(basis, values.T, rcond=None)
    residual = values - (basis @ coef).T
    return coef[0] + 1j * coef[1], np.sqrt(np.mean(residual**2, axis=-1))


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
        Periods of ``f_min`` in the fitting window, >= 1; default 5.
    settle_cycles : int, optional
        Periods of ``f_min`` left to settle first, >= 0; default 10.
    settle_time : float, optional
        Least settling time (s), >= 0; default 10 s, in which the paper's
        passive car (slowest mode: 0.69 1/s) decays to 1e-3.
    engine : {None, "numpy", "jax"}, optional
        Engine of :func:`mrcontrol.simulate_batch`.
    params : dict, optional
        python-control parameters (``<block>_<name>``) for every scenario.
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
        a settled linear system) describe the test.

    Raises
    ------
    ValueError
        If a frequency or the amplitude is not > 0, frequencies repeat, an
        output is not one of the system's, or ``cycles``, ``settle_cycles``
        or ``settle_time`` is out of range.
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
    cycles = integer(cycles, "cycles", low=1)
    settle_cycles = integer(settle_cycles, "settle_cycles", low=0)
    settle_time = real(settle_time, "settle_time", low=0.0)
    if step is None:
        step = min(default_step(system), 1.0 / (_STEPS_PER_PERIOD * f[-1]))
    step = positive(step, "step")
    if dt is None:
        dt = step * max(1, math.floor(1.0 / (_SAMPLES_PER_PERIOD * f[-1] * step)))
    dt = positive(dt, "dt")
    window = cycles / f[0]
    duration = max(settle_time, settle_cycles / f[0]) + window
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
        gains[:, k], residual = _fit(time[last], y[:, k, last], fk)
        gains[:, k] /= amplitude
        with np.errstate(divide="ignore", invalid="ignore"):     # an output that stays 0
            distortion[:, k] = residual / (np.abs(gains[:, k]) * amplitude / np.sqrt(2.0))
        before = (time >= end - 2.0 * span - 1e-9 * dt) & (time <= end - span + 1e-9 * dt)
        if end - 2.0 * span >= -1e-9 * dt:
            previous = _fit(time[before], y[:, k, before], fk)[0] / amplitude
            change = np.abs(previous - gains[:, k]) / np.maximum(np.abs(gains[:, k]), 1e-300)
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
    response = simulate_batch(system, roads, duration, params=params, engine=engine,
                              outputs=outputs, dt=dt, step=step)
    keep = response.time >= discard - 1e-9 * dt
    time = response.time[keep]
    y = np.asarray(response.outputs).reshape(len(outputs), len(roads), -1)[..., keep]
    x = np.stack([road(time) for road in roads])
    if nperseg is None:
        nperseg = 2 ** max(4, math.floor(math.log2(max(time.size // 2, 1))))
    nperseg = integer(nperseg, "nperseg", low=16, high=time.size)
    options = {"fs": 1.0 / dt, "nperseg": nperseg, "axis": -1}
    freq, gxx = scipy.signal.welch(x, **options)
    gxy = scipy.signal.csd(np.broadcast_to(x, y.shape), y, **options)[1]
    gyy = scipy.signal.welch(y, **options)[1]
    sxx, sxy, syy = gxx.sum(axis=0), gxy.sum(axis=1), gyy.sum(axis=1)
    positive_f = freq > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        gains = sxy / sxx
        coherence = np.abs(sxy) ** 2 / (sxx * syy)
    frd = _frd(gains[:, positive_f], freq[positive_f], outputs,
               f"{system.name}_random_road_H1")
    frd.coherence = coherence[:, positive_f]
    return frd


def _measured_items(systems):
    """``[(label, value)]`` of :func:`plot_loop_transmissibility`'s ``systems``, checked."""
    if isinstance(systems, (str, control.FrequencyResponseData)):
        systems = [systems]
    if isinstance(systems, dict):
        items = [(str(k), v) for k, v in systems.items()]
        for label, value in items:
            if value is not None and not isinstance(
                    value, (str, control.InputOutputSystem, control.FrequencyResponseData)):
                raise TypeError(f"systems[{label!r}] must be a controller name, None, a "
                                "python-control block or system, or a FrequencyResponseData, "
                                f"got {type(value).__name__}")
    else:
        items = []
        for value in sequence(systems, "systems"):
            if isinstance(value, control.FrequencyResponseData):
                items.append((value.name, value))
            elif isinstance(value, str):
                items.append((value, value))
            else:
                raise TypeError("systems must be controller names or FrequencyResponseData "
                                "(a dict {label: value} for blocks and systems), got "
                                f"{type(value).__name__}")
    if not items:
        raise ValueError("systems must hold at least one controller or frequency response")
    for _, value in items:
        if isinstance(value, str) and value not in CONTROLLERS:
            raise ValueError(f"systems: unknown controller {value!r}; available controllers "
                             f"are {', '.join(CONTROLLERS)}")
    return items


def plot_loop_transmissibility(systems, frequencies=None, amplitude=0.01, output=None, *,
                               roads=None, duration=20.0, damper=None, car=None, params=None,
                               engine=None, phase=False, Hz=True, dB=False, ax=None, title=None,
                               figsize=None):
    """Measured gains of several loops over the passive car's linear transmissibility.

    As :func:`mrcontrol.plot_transmissibility`, every unit of gain has its
    own axes: displacement ratios (dimensionless) apart from accelerations
    per road displacement (1/s^2). Every loop is drawn in the colour of its
    controller (:func:`mrcontrol.analysis.controller_color`; labels such as
    ``"fuzzy 5 mm"`` take the colour of ``fuzzy`` and another line style),
    the linear passive car as a broad pale line of the passive colour.

    A nonlinear loop has no transfer function: a stepped sine gives the
    gain and phase of the *fundamental harmonic* of its steady response at
    one amplitude (what it leaves, harmonics and transients, is in
    ``distortion``), and a random-road H1 estimate the best linear fit at
    the roads' level. ``phase=True`` draws these phases; they describe the
    fundamental only, not the whole (distorted) response.

    Parameters
    ----------
    systems : sequence of str, or dict
        Controllers as for :func:`mrcontrol.compare`: names of
        :data:`mrcontrol.CONTROLLERS` (or already measured
        :class:`control.FrequencyResponseData`, labelled by their name), or
        ``{label: value}`` where a value is a controller block, ``None``
        (the passive car), a name, a wired system with input ``x_r``, or a
        :class:`control.FrequencyResponseData` already measured (drawn as
        it is: the outputs of ``output`` it has).
    frequencies : array_like, optional
        Stepped-sine frequencies (Hz); 12 from 0.5 to 20 Hz by default.
    amplitude : float, optional
        Stepped-sine road amplitude (m); default 0.01.
    output : str or sequence of str, optional
        Outputs drawn, plant outputs for the linear curve; by default the
        seat displacement and acceleration ``("x_p", "a_p")``, those of them
        the measured responses have if every one was measured already.
    roads : Road or sequence of Road, optional
        If given, the gains are random-road H1 estimates over these roads
        (:func:`random_road_transmissibility`, ``duration`` seconds), not
        stepped sines.
    duration : float, optional
        Simulated time of the random roads (s); default 20.
    damper, car : optional
        Damper and plant parameters of the loops built here (see
        :func:`mrcontrol.closed_loop`); ``car`` also sets the linear curve.
    params : dict, optional
        python-control parameters for every simulation.
    engine : {None, "numpy", "jax"}, optional
        Simulation engine.
    phase, Hz, dB : bool, optional
        Phase axes under the magnitudes (default False), frequency in Hz
        (default True), magnitudes in dB (default False: log scale).
    ax : array of matplotlib.axes.Axes, optional
        Axes to draw in, of the figure's shape ``(1 + phase, n_units)``.
    title : str, optional
        Figure title.
    figsize : (float, float), optional
        Size of a new figure (inches).

    Returns
    -------
    control.ControlPlot
        As :func:`mrcontrol.plot_transmissibility`: ``axes`` and ``lines``
        of shape ``(1 + phase, n_units)``; in each axes the linear curve is
        the first line, the measured gains follow (stepped sines with
        markers). (Earlier versions drew one output in one axes.)

    Raises
    ------
    ValueError
        If a controller name or an output is unknown, a measured response
        has none of the outputs, or as the estimators.
    TypeError
        If ``systems`` is not a sequence of names or a dict, or as the
        estimators.
    """
    items = _measured_items(systems)
    outputs = check_signal_names(("x_p", "a_p") if output is None else output,
                                 list(OUTPUT_NAMES), "output")
    if output is None and all(isinstance(v, control.FrequencyResponseData) for _, v in items):
        outputs = [o for o in outputs if any(o in v.output_labels for _, v in items)] or outputs
    pending = {k: v for k, v in items if not isinstance(v, control.FrequencyResponseData)}
    built = closed_loops(pending, damper=damper, car=car) if pending else {}
    f = _frequencies(np.geomspace(0.5, 20.0, 12) if frequencies is None else frequencies)
    measured = {}
    for key, value in items:
        if isinstance(value, control.FrequencyResponseData):
            if not set(outputs) & set(value.output_labels):
                raise ValueError(f"systems[{key!r}]: the response has none of the outputs "
                                 f"{', '.join(outputs)} (it has "
                                 f"{', '.join(value.output_labels)})")
            measured[key] = value
        elif roads is not None:
            measured[key] = random_road_transmissibility(
                built[key], roads, duration, outputs, engine=engine, params=params)
        else:
            measured[key] = stepped_sine_transmissibility(
                built[key], f, amplitude, outputs, engine=engine, params=params)
    low = min([f[0], *(d.omega[0] / (2 * np.pi) for d in measured.values())])
    high = max([f[-1], *(d.omega[-1] / (2 * np.pi) for d in measured.values())])
    linear = transmissibility(car, outputs, 2 * np.pi * np.geomspace(low, high, 400))
    units = [_gain_unit(o)[0] for o in outputs]
    rank = {o: units[:k].count(u) for k, (o, u) in enumerate(zip(outputs, units))}

    several = len(set(units)) < len(units)     # an axes with several outputs

    def name(label, o):
        return f"{label}: {o}/x_r" if several else label

    curves = [(name("passive car (linear)", o), linear, o,
               {"color": controller_color("passive"), "linewidth": 3.0, "alpha": 0.3,
                "linestyle": _LINESTYLES[rank[o] % len(_LINESTYLES)]}) for o in outputs]
    styles = controller_styles(list(measured))
    for key, frd in measured.items():
        style = styles[key]
        start = _LINESTYLES.index(style["linestyle"])
        marked = frd.omega.size <= _MARKED_POINTS           # a stepped sine, not a spectrum
        for o in outputs:        # outputs in one axes: other markers, or line styles
            if o in frd.output_labels:
                props = {"color": style["color"], "linestyle": style["linestyle"],
                         "marker": _MARKERS[rank[o] % len(_MARKERS)], "markersize": 4} \
                    if marked else {"color": style["color"], "linestyle": _LINESTYLES[
                        (start + rank[o]) % len(_LINESTYLES)]}
                curves.append((name(key, o), frd, o, props))
    return _plot_gains(curves, phase=phase, Hz=Hz, dB=dB, ax=ax, figsize=figsize,
                       title=title or "Gains from the road x_r")

"""Measured gains of several loops drawn over the passive car's linear transmissibility.

:func:`plot_loop_transmissibility` measures each loop with the estimators of
:mod:`.frequency` (stepped sines, or random-road H1 estimates) unless it is
given a measured :class:`control.FrequencyResponseData`, and draws them as
:func:`mrcontrol.plot_transmissibility` draws a linear one.
"""

from __future__ import annotations

import control
import numpy as np

from ..blocks.checks import sequence
from ..controllers import CONTROLLERS
from ..loop.closedloop import closed_loops
from ..model.signals import OUTPUT_NAMES, check_signal_names
from .frequency import _frequencies, random_road_transmissibility, stepped_sine_transmissibility
from .linear import transmissibility
from .plotting import _LINESTYLES, _gain_unit, _plot_gains, controller_color, controller_styles

__all__ = ["plot_loop_transmissibility"]

#: Measured gains with at most this many frequencies are drawn with markers.
_MARKED_POINTS = 60
#: Markers of the outputs that share an axes.
_MARKERS = ("o", "s", "^", "D")
#: Stepped-sine amplitude (m) and random-road duration (s) by default.
_AMPLITUDE, _DURATION = 0.01, 20.0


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


def plot_loop_transmissibility(systems, frequencies=None, amplitude=None, output=None, *,
                               roads=None, duration=None, damper=None, car=None, params=None,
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
        They also widen the linear curve's range; not with ``roads``.
    amplitude : float, optional
        Stepped-sine road amplitude (m); default 0.01; not with ``roads``.
    output : str or sequence of str, optional
        Outputs drawn, plant outputs for the linear curve; by default the
        seat displacement and acceleration ``("x_p", "a_p")``, those of them
        the measured responses have if every one was measured already.
    roads : Road or sequence of Road, optional
        If given, the gains are random-road H1 estimates over these roads
        (:func:`random_road_transmissibility`, ``duration`` seconds), not
        stepped sines.
    duration : float, optional
        Simulated time of the random roads (s); default 20; only with
        ``roads``.
    damper, car : optional
        Damper and plant parameters of the loops built here (see
        :func:`mrcontrol.closed_loop`); ``car`` also sets the linear curve.
    params : dict, optional
        python-control parameters for every simulation, one value each.
    engine : {None, "numpy", "jax"}, optional
        Simulation engine.

    ``amplitude``, ``roads``, ``duration``, ``damper``, ``params`` and
    ``engine`` describe the measurements made here: they are an error when
    every value of ``systems`` is measured already, as are the stepped-sine
    arguments with ``roads`` and ``duration`` without them (never a silently
    ignored argument).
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
    if roads is not None and (frequencies is not None or amplitude is not None):
        raise ValueError("frequencies and amplitude are those of stepped sines; with roads the "
                         "gains are random-road H1 estimates: pass one or the other")
    if roads is None and duration is not None:
        raise ValueError("duration is the simulated time of the random roads; pass roads "
                         "with it (stepped sines set their own duration)")
    if all(isinstance(v, control.FrequencyResponseData) for _, v in items):
        given = [name for name, value in (("amplitude", amplitude), ("roads", roads),
                                          ("duration", duration), ("damper", damper),
                                          ("params", params), ("engine", engine))
                 if value is not None]
        if given:
            raise ValueError(f"{', '.join(given)} describe(s) the measurements made here, but "
                             "every value of systems is measured already")
    amplitude = _AMPLITUDE if amplitude is None else amplitude
    duration = _DURATION if duration is None else duration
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

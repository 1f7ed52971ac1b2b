"""Plots of time responses and comparisons, and the colours of the controllers.

Every plot function of the toolbox returns a :class:`control.ControlPlot`
(``lines`` and ``axes`` as numpy object arrays, ``figure`` and ``legend``),
like python-control's own plots, and draws a controller in the colour
:func:`controller_color` gives it, so that it looks the same in all figures.
A figure made here uses matplotlib's constrained layout, so no label is
clipped, and puts its legend outside the axes.
"""

from __future__ import annotations

import re
import zlib

import control
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from ..blocks.checks import at_most, positive, sequence
from ..metrics.basic import signal
from ..model.signals import SIGNAL_DESCRIPTIONS

__all__ = ["controller_color", "plot_responses"]

#: Colours of the registry's controllers (:data:`mrcontrol.CONTROLLERS`); a
#: fixed table, so that adding a controller never changes another's colour.
_CONTROLLER_COLORS = {
    "passive": "#222222",
    "constant_0A": "#7f7f7f",
    "constant_max": "#8c564b",
    "fuzzy": "#1f77b4",
    "skyhook_on_off": "#ff7f0e",
    "skyhook": "#2ca02c",
    "groundhook": "#d62728",
    "hybrid": "#9467bd",
    "add": "#e377c2",
    "sh_add": "#bcbd22",
    "pid": "#17becf",
    "lqr": "#393b79",
    "lqr_dyke": "#8c6d31",
}

#: The rest of the palette, for names outside the registry.
_OTHER_COLORS = ("#637939", "#843c39", "#7b4173", "#3182bd", "#e6550d", "#31a354",
                 "#756bb1", "#a55194", "#6baed6", "#fd8d3c")

#: Line styles of the curves that share a colour in one axes.
_LINESTYLES = ("-", "--", "-.", ":")

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _controller_key(name):
    """The registry name ``name`` starts with (``"fuzzy 5 mm"``: ``"fuzzy"``), or ``None``."""
    if name in _CONTROLLER_COLORS:
        return name
    word = _WORD.match(name)
    return word.group() if word and word.group() in _CONTROLLER_COLORS else None


def controller_color(name):
    """The colour in which every figure of the toolbox draws a controller.

    Parameters
    ----------
    name : str
        Controller name: a key of :data:`mrcontrol.CONTROLLERS` (``"passive"``
        included), a label that starts with one (``"fuzzy 5 mm"``,
        ``"skyhook (tuned)"``: the controller's colour), or any other label.

    Returns
    -------
    str
        A hex colour (``"#rrggbb"``). A registry name has its own colour; any
        other name gets one of the remaining colours of the palette, chosen
        from a checksum of the name, so the same name always gets the same
        colour (in every figure, session and process). In one figure, two
        such names that would share a colour are told apart: the later one
        takes the next free colour of the palette.

    Raises
    ------
    TypeError
        If ``name`` is not a string.

    Examples
    --------
    >>> controller_color("skyhook")
    '#2ca02c'
    >>> controller_color("skyhook (tuned)") == controller_color("skyhook")
    True
    >>> controller_color("my design") == controller_color("my design")
    True
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a controller name (a string), got {name!r}")
    key = _controller_key(name)
    if key is not None:
        return _CONTROLLER_COLORS[key]
    return _OTHER_COLORS[zlib.crc32(name.encode("utf-8")) % len(_OTHER_COLORS)]


def controller_styles(labels):
    """``{label: {"color", "linestyle"}}``: one colour per controller in a figure.

    Labels of one controller (``"fuzzy 5 mm"``, ``"fuzzy 25 mm"``) share its
    colour and differ in line style; names outside the registry that
    collide move on to the next free colour of the palette.
    """
    keys = {label: _controller_key(label) or label for label in labels}
    used = {_CONTROLLER_COLORS[k] for k in keys.values() if k in _CONTROLLER_COLORS}
    colors = {}
    for key in dict.fromkeys(keys.values()):
        if key in _CONTROLLER_COLORS:
            colors[key] = _CONTROLLER_COLORS[key]
            continue
        start = _OTHER_COLORS.index(controller_color(key))
        free = [c for k in range(len(_OTHER_COLORS))
                if (c := _OTHER_COLORS[(start + k) % len(_OTHER_COLORS)]) not in used]
        colors[key] = free[0] if free else _OTHER_COLORS[start]
        used.add(colors[key])
    styles, counts = {}, {}
    for label, key in keys.items():
        count = counts[key] = counts.get(key, -1) + 1
        styles[label] = {"color": colors[key],
                         "linestyle": _LINESTYLES[count % len(_LINESTYLES)]}
    return styles


def axes_grid(ax, nrows, ncols, figsize, **subplots):
    """``(figure, axes of shape (nrows, ncols), made_here)`` from ``ax`` or a new figure."""
    if ax is None:
        fig, axes = plt.subplots(nrows, ncols, squeeze=False, layout="constrained",
                                 figsize=figsize, **subplots)
        return fig, axes, True
    flat = [ax] if isinstance(ax, Axes) else None
    if flat is None:
        try:
            flat = list(np.asarray(ax, dtype=object).ravel())
        except (TypeError, ValueError):
            flat = []
    if not flat or not all(isinstance(a, Axes) for a in flat):
        raise TypeError(f"ax must be a matplotlib Axes or an array of them, got {ax!r}")
    if len(flat) != nrows * ncols:
        raise ValueError(f"ax must hold {nrows * ncols} axes ({nrows} rows of {ncols}) for "
                         f"this figure, got {len(flat)}")
    return flat[0].figure, np.array(flat, dtype=object).reshape(nrows, ncols), False


def figure_legend(fig, axes, made_here, handles=None, labels=None, **kwargs):
    """A legend outside the data: right of the figure, or of the top-right axes."""
    if handles is None:
        handles, labels = axes[0, -1].get_legend_handles_labels()
        seen = set(labels)
        for other in axes.flat:
            for h, text in zip(*other.get_legend_handles_labels()):
                if text not in seen:
                    handles.append(h)
                    labels.append(text)
                    seen.add(text)
    if not handles:
        return None
    kwargs.setdefault("fontsize", "small")
    if made_here:
        return fig.legend(handles, labels, loc="outside right upper", **kwargs)
    return axes[0, -1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                              borderaxespad=0.0, **kwargs)


def _check_figsize(figsize):
    if figsize is None:
        return None
    if isinstance(figsize, (str, bytes)) or not hasattr(figsize, "__len__") or \
            len(figsize) != 2:
        raise TypeError(f"figsize must be a pair (width, height) in inches, got {figsize!r}")
    return tuple(at_most(positive(v, "figsize"), 100.0, "figsize") for v in figsize)


def plot_responses(responses, signals=("x_r", "a_p", "x_p"), *, title=None, figsize=None,
                   ax=None):
    """Overlay the time histories of several responses, one signal per axes.

    Every response is drawn in the colour of its label
    (:func:`controller_color`); the road ``x_r``, the same for all, is
    drawn once, in grey.

    Parameters
    ----------
    responses : dict or control.TimeResponseData
        ``{label: response}`` (a single response is labelled by its system
        name).
    signals : sequence of str, optional
        Signal names (outputs, states or inputs); by default the road, the
        seat acceleration and the seat displacement, as in the paper's Figs.
        5 and 6.
    title : str, optional
        Figure title.
    figsize : (float, float), optional
        Figure size in inches (a new figure only).
    ax : array of matplotlib.axes.Axes, optional
        One axes per signal to draw in; by default a new figure with
        constrained layout and the legend right of the axes.

    Returns
    -------
    control.ControlPlot
        With ``lines`` and ``axes`` of shape ``(len(signals), 1)`` (numpy
        object arrays; ``lines[k, 0]`` the list of lines of signal ``k``),
        ``figure`` and ``legend``.

    Raises
    ------
    ValueError
        If a signal is missing from a response, or ``ax`` holds another
        number of axes than signals.
    """
    if isinstance(responses, control.TimeResponseData):
        responses = {responses.sysname or "response": responses}
    if not isinstance(responses, dict) or not responses or \
            not all(isinstance(r, control.TimeResponseData) for r in responses.values()):
        raise TypeError("responses must be a TimeResponseData or a non-empty dict of them")
    signals = [signals] if isinstance(signals, str) else sequence(signals, "signals")
    if not signals or not all(isinstance(s, str) for s in signals):
        raise TypeError(f"signals must be signal names, got {signals!r}")
    for response in responses.values():          # every signal found before drawing
        for name in signals:
            signal(response, name)
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string or None, got {title!r}")
    figsize = _check_figsize(figsize)
    labels = [str(label) for label in responses]
    styles = controller_styles(labels)
    fig, axes, made_here = axes_grid(ax, len(signals), 1,
                                      figsize or (7.6, 1.9 * len(signals) + 0.8), sharex=True)
    lines = np.empty((len(signals), 1), dtype=object)
    for row, name in enumerate(signals):
        ax = axes[row, 0]
        lines[row, 0] = []
        for label, response in zip(labels, responses.values()):
            time, values = signal(response, name)
            if name == "x_r":        # the road is the same for every response
                lines[row, 0] += ax.plot(time, values, color="0.45", label="_road")
                break
            lines[row, 0] += ax.plot(time, values, label=label, **styles[label])
        description, unit = SIGNAL_DESCRIPTIONS.get(name, (name, ""))
        ax.set_ylabel(f"{name} ({unit})" if unit else name)
        ax.set_title(description, fontsize="small", loc="left")
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    legend = figure_legend(fig, axes, made_here)
    if title:
        fig.suptitle(title)
    return control.ControlPlot(lines, axes, fig, legend=legend)


# --- gains from the road: one axes per unit ----------------------------------------------

#: Gains from the road displacement (m) by the unit of the output: the
#: gain's unit, its symbol and the title of its axes.
_GAIN_UNITS = {"m": ("-", "x", "displacement ratios"),
               "m/s": ("1/s", "v", "velocity per road displacement"),
               "m/s^2": ("1/s^2", "a", "acceleration per road displacement"),
               "N": ("N/m", "F", "force per road displacement"),
               "A": ("A/m", "i", "current per road displacement")}
_GAIN_ORDER = [unit for unit, _, _ in _GAIN_UNITS.values()]


def _gain_unit(output):
    """``(unit, symbol, axes title)`` of the gain from ``x_r`` (m) to ``output``."""
    unit = SIGNAL_DESCRIPTIONS.get(output, (None, None))[1]
    if unit in _GAIN_UNITS:
        return _GAIN_UNITS[unit]
    return (f"{unit}/m" if unit and unit != "-" else "1/m"), "y", "gain from the road"


def _plot_gains(curves, *, phase=False, Hz=True, dB=False, ax=None, title=None,
                figsize=None):
    """Gains from the road, one column of axes per unit, phase below if asked.

    ``curves`` is a list of ``(label, frd, output, line properties)``; the
    legend has one entry per label. Returns a :class:`control.ControlPlot`
    whose ``axes`` and ``lines`` have shape ``(1 + phase, n_units)``.
    """
    for flag, name in ((phase, "phase"), (Hz, "Hz"), (dB, "dB")):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {flag!r}")
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string or None, got {title!r}")
    figsize = _check_figsize(figsize)
    units = {}
    for _, _, output, _ in curves:
        unit, symbol, name = _gain_unit(output)
        units.setdefault(unit, (symbol, name))
    order = sorted(units, key=lambda u: (_GAIN_ORDER.index(u) if u in _GAIN_ORDER
                                         else len(_GAIN_ORDER)))
    nrows, ncols = 1 + bool(phase), len(order)
    fig, axes, made_here = axes_grid(
        ax, nrows, ncols, figsize or (4.4 * ncols + 2.0, 3.0 * nrows + 0.6), sharex=True)
    lines = np.empty((nrows, ncols), dtype=object)
    for index in np.ndindex(lines.shape):
        lines[index] = []
    handles = {}
    for label, frd, output, props in curves:
        column = order.index(_gain_unit(output)[0])
        inputs = list(frd.input_labels)
        gain = np.asarray(frd.frdata)[list(frd.output_labels).index(output),
                                       inputs.index("x_r") if "x_r" in inputs else 0]
        f = np.asarray(frd.omega) / (2 * np.pi) if Hz else np.asarray(frd.omega)
        magnitude = np.abs(gain)
        ax_m = axes[0, column]
        if dB:
            with np.errstate(divide="ignore"):
                (line,) = ax_m.semilogx(f, 20 * np.log10(magnitude), label=label, **props)
        else:
            (line,) = ax_m.loglog(f, magnitude, label=label, **props)
        lines[0, column].append(line)
        handles.setdefault(label, line)
        if phase:
            degrees = np.degrees(np.unwrap(np.angle(gain)))
            lines[1, column] += axes[1, column].semilogx(f, degrees, label=label, **props)
    for column, unit in enumerate(order):
        ax_m = axes[0, column]
        symbol, name = units[unit]
        ax_m.set_title(name, fontsize="medium")
        if dB:
            ax_m.set_ylabel(f"|{symbol} / x_r| (dB)" if unit == "-" else
                            f"|{symbol} / x_r| (dB re 1 {unit})")
        else:
            ax_m.set_ylabel(f"|{symbol} / x_r| ({unit})")
        if phase:
            axes[1, column].set_ylabel("phase (deg)")
        for a in axes[:, column]:
            a.grid(True, which="both", alpha=0.3)
        axes[-1, column].set_xlabel("frequency (Hz)" if Hz else "frequency (rad/s)")
    legend = figure_legend(fig, axes, made_here, list(handles.values()), list(handles))
    if title:
        fig.suptitle(title)
    return control.ControlPlot(lines, axes, fig, legend=legend)

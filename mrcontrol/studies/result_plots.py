"""Plots of a study's table (:func:`mrcontrol.study`): box plots and a metric against speed.

Both draw every factor the study varies (:mod:`.results`): a group of boxes
per road and speed, a box or curve per controller and value of its own
gains, so that no box or curve pools scenarios of different speeds.
"""

from __future__ import annotations

import control
import numpy as np

from ..analysis.plotting import controller_color
from ..blocks.checks import real, sequence
from .results import _by, _check_table, _design_factors, _metric_names, _names, _own_factors

__all__ = ["plot_study_boxes", "plot_study_speed"]


def _panels(ax, count, figsize):
    """A figure of ``count`` panels in a row, or the given axes (one panel)."""
    import matplotlib.pyplot as plt
    from matplotlib.axes import Axes

    if ax is None:
        fig, axes = plt.subplots(1, count, figsize=(figsize[0] * count, figsize[1]),
                                 squeeze=False, sharey=True)
        return fig, axes
    if not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None, got {type(ax).__name__}")
    if count != 1:
        raise ValueError(f"ax is one axes but the plot has {count} panels (one per value of "
                         "facet); leave ax out")
    axes = np.empty((1, 1), dtype=object)
    axes[0, 0] = ax
    return ax.figure, axes


def _plot(fig, axes, artists, legend):
    """The :class:`control.ControlPlot` of a row of panels."""
    lines = np.empty(axes.shape, dtype=object)
    for k, drawn in enumerate(artists):
        lines[0, k] = list(drawn)
    return control.ControlPlot(lines, axes, fig, legend=legend)


def _metric_label(name):
    from ..metrics.registry import get_metric

    try:
        metric = get_metric(name)
    except ValueError:
        return name
    return f"{metric.label} ({metric.unit})" if metric.unit else metric.label


def _value_text(name, value):
    """One factor's value as a label: ``ISO C``, ``20 m/s``, ``controller_c_sky=1500``."""
    if name in ("controller", "road"):
        return str(value)
    if _missing(value):
        return f"no {name}"
    return f"{value:g} m/s" if name == "speed" else f"{name}={value:g}"


def _missing(value):
    return value is None or (isinstance(value, float) and np.isnan(value))


def _groups(table, names):
    """``[(key, rows)]`` of the combinations of ``names`` present, in order (NaN last, as
    ``None`` in the key so that keys compare equal)."""
    if not names:
        return [((), table)]
    grouped = table.groupby(names, observed=True, sort=True, dropna=False)
    return [(tuple(None if _missing(v) else v for v in (key if isinstance(key, tuple)
                                                       else (key,))), rows)
            for key, rows in grouped]


def _label(names, key):
    """A group's label: its values, a factor that does not act on it left out."""
    pairs = [(n, v) for n, v in zip(names, key) if not _missing(v)]
    head = [_value_text(n, v) for n, v in pairs if n == "controller"]
    rest = [_value_text(n, v) for n, v in pairs if n != "controller"]
    if not head:
        return ", ".join(rest)
    return " ".join(head + ([f"({', '.join(rest)})"] if rest else []))


def _categories(series):
    present = set(series.dropna().unique())
    return [c for c in getattr(series, "cat", series).categories if c in present] \
        if hasattr(series, "cat") else sorted(present)


def _hues(table):
    """The controller and the factors of its own (gains): what colours a box or line."""
    return ["controller", *_own_factors(table, _design_factors(table))]


def plot_study_boxes(table, metric, by=None, facet=None, ax=None):
    """Box plots of a metric per controller, for each group of the study's factors.

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metric : str
        Metric column.
    by : str or sequence of str, optional
        Factors along the x axis (one group of boxes per combination); by
        default every factor the study varies (road, speed, listed plant
        parameters) but the controller, its own gains and ``facet``.
    facet : str or sequence of str, optional
        Factors drawn as separate panels side by side (e.g. ``"speed"``),
        one per combination; none by default.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (one panel only); a new figure by default.

    Returns
    -------
    control.ControlPlot
        With ``axes`` of shape ``(1, panels)``, ``figure``, ``legend``
        (one entry per controller, and per value of a controller's own
        gains, e.g. ``sky (controller_c_sky=1500)``) and ``lines`` of the
        same shape: ``lines[0, k]`` is the list of the boxes (patches) of
        panel ``k``, entry by entry, each in the order of the groups it
        has. Each controller is drawn in its colour
        (:func:`mrcontrol.analysis.controller_color` of its label), its
        gains in hatches.

    Raises
    ------
    ValueError
        For an unknown metric or factor, a table without a study's
        columns, or ``ax`` with several panels.
    TypeError
        If ``table`` is not a DataFrame or ``ax`` not an Axes.
    """
    from matplotlib.patches import Patch

    metric = _metric_names(_check_table(table), [metric])[0]
    hues = _hues(table)
    facet = [] if facet is None else _by(table, facet)
    by = [f for f in _design_factors(table) if f not in hues and f not in facet] \
        if by is None else _by(table, by)
    panels, entries = _groups(table, facet), _groups(table, hues)
    widest = max(len(_groups(rows, by)) for _, rows in panels)
    size = (max(4.0, 0.35 * widest * len(entries) + 1.5), 4.0)
    fig, axes = _panels(ax, len(panels), size)
    width, hatches = 0.8 / len(entries), ["", "//", "..", "xx", "\\\\", "++"]
    handles, drawn = {}, []
    for k, (fkey, rows) in enumerate(panels):
        ax = axes[0, k]
        groups = [key for key, _ in _groups(rows, by)]
        boxes = []
        for j, (hkey, _) in enumerate(entries):
            label, color = _label(hues, hkey), controller_color(str(hkey[0]))
            hatch = hatches[sum(1 for key, _ in entries[:j] if key[0] == hkey[0]) % 6]
            mine = dict(_groups(_match(rows, hues, hkey), by))
            keep = [g for g, key in enumerate(groups) if key in mine]
            data = [mine[groups[g]][metric].dropna().to_numpy() for g in keep]
            if not keep:
                continue
            positions = np.array(keep) + (j - (len(entries) - 1) / 2) * width
            style = {"facecolor": color, "alpha": 0.6, "hatch": hatch}
            boxes += ax.boxplot(data, positions=positions, widths=0.9 * width,
                                patch_artist=True, manage_ticks=False, boxprops=style,
                                medianprops={"color": "black"},
                                flierprops={"markersize": 3})["boxes"]
            handles.setdefault(label, Patch(label=label, **style))
        drawn.append(boxes)
        ax.set_xticks(np.arange(len(groups)), [_label(by, key).replace(", ", "\n")
                                               for key in groups])
        ax.set_xlim(-0.6, len(groups) - 0.4)
        ax.set_xlabel(", ".join(by))
        if facet:
            ax.set_title(", ".join(_value_text(n, v) for n, v in zip(facet, fkey)))
        ax.grid(True, axis="y", alpha=0.3)
    axes[0, 0].set_ylabel(_metric_label(metric))
    legend = axes[0, 0].legend(handles=list(handles.values()), fontsize="small")
    return _plot(fig, axes, drawn, legend)


def _match(rows, names, key):
    """The rows whose columns ``names`` equal ``key`` (NaN equal to NaN)."""
    mask = np.ones(len(rows), dtype=bool)
    for name, value in zip(names, key):
        column = rows[name]
        same = column.isna() if _missing(value) else (column == value)
        mask &= same.to_numpy(dtype=bool)
    return rows[mask]


def plot_study_speed(table, metric, road=None, ax=None, percentiles=(5, 95)):
    """A metric against speed: the mean per controller and road, with a percentile band.

    One curve per controller (and value of its own gains), road and value
    of the other factors the study varies; each with its band, labelled,
    translucent and edged so that overlapping bands read.

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metric : str
        Metric column.
    road : str or sequence of str, optional
        Road labels to draw; every road driven at a speed by default.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure by default.
    percentiles : (float, float) or None, optional
        Band drawn around the mean; ``None`` for none.

    Returns
    -------
    control.ControlPlot
        With ``axes`` of shape ``(1, 1)``, ``figure``, ``legend`` (each
        curve, then each band as ``<curve>: p5-p95``) and ``lines`` of
        shape ``(1, 1)``: ``lines[0, 0]`` is the list of the mean curves.
        Each controller is drawn in its colour
        (:func:`mrcontrol.analysis.controller_color` of its label), each
        road in its own line style, each value of its gains or of another
        factor with its own marker.

    Raises
    ------
    ValueError
        For an unknown metric or road, a table without a study's columns,
        or if no road of the table has a speed.
    TypeError
        If ``table`` is not a DataFrame, ``ax`` not an Axes, or
        ``percentiles`` not a pair of numbers or None.
    """
    metric = _metric_names(_check_table(table), [metric])[0]
    if percentiles is not None:
        percentiles = sequence(percentiles, "percentiles")
        if len(percentiles) != 2:
            raise TypeError(f"percentiles must be a pair (low, high) or None, got "
                            f"{percentiles!r}")
        percentiles = [real(q, "percentiles", low=0.0, high=100.0) for q in percentiles]
    rows = table[table["speed"].notna()]
    roads = _categories(rows["road"]) if road is None else _names(road, "road")
    unknown = [r for r in roads if r not in set(rows["road"].astype(str))]
    if unknown or not roads:
        raise ValueError(f"no scenario with a speed on road(s) {unknown or roads}; roads "
                         f"driven at a speed: {', '.join(map(str, _categories(rows['road'])))}")
    rows = rows[rows["road"].astype(str).isin(roads)]
    names = [f for f in _design_factors(table) if f != "speed"]
    if len(roads) == 1:
        names.remove("road")
    fig, axes = _panels(ax, 1, (6.0, 4.0))
    ax = axes[0, 0]
    lines, bands, markers, seen = [], [], "os^Dv<>", {}
    for key, part in _groups(rows, names):
        values = dict(zip(names, key))
        color = controller_color(str(values["controller"]))
        name = str(values.get("road", roads[0]))
        marker = seen.setdefault((values["controller"], name), [])
        label = _label(names, key)
        grouped = part.groupby("speed")[metric]
        mean = grouped.mean()
        lines += ax.plot(mean.index, mean.to_numpy(), ["-", "--", ":", "-."][
            roads.index(name) % 4], color=color, marker=markers[len(marker) % 7],
            markersize=3, label=label)
        marker.append(key)
        if percentiles is not None:
            low, high = (grouped.quantile(q / 100.0) for q in percentiles)
            bands.append(ax.fill_between(
                mean.index, low.to_numpy(), high.to_numpy(), facecolor=color, alpha=0.2,
                edgecolor=color, linewidth=0.6, linestyle=lines[-1].get_linestyle(),
                label=f"{label}: p{percentiles[0]:g}-p{percentiles[1]:g}"))
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel(_metric_label(metric))
    legend = ax.legend(handles=[*lines, *bands], fontsize="small")
    ax.grid(True, alpha=0.3)
    return _plot(fig, axes, [lines], legend)

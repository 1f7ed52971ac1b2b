"""Summaries and plots of a study's table (:func:`mrcontrol.study`).

Every helper takes the tidy table a study returns (or
:func:`mrcontrol.read_study` reads): statistics per controller and road,
rankings, the paired change against a baseline controller, box plots per
controller per road, and a metric against speed.
"""

from __future__ import annotations

import control
import numpy as np

from ..analysis.plotting import controller_color
from ..blocks.checks import real, sequence

__all__ = ["study_summary", "study_ranking", "study_improvement", "plot_study_boxes",
           "plot_study_speed"]

_FIXED = ("scenario", "controller", "road", "speed", "seed")


def _check_table(table):
    """``table`` if it is a study's DataFrame: one with the columns a study writes."""
    import pandas as pd

    accepted = (f"a pandas DataFrame written by mrcontrol.study (columns "
                f"{', '.join(_FIXED)}, then parameters and metrics)")
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"table must be {accepted}, got {type(table).__name__}")
    missing = [c for c in _FIXED if c not in table.columns]
    if missing:
        raise ValueError(f"table must be {accepted}; it has no column(s) "
                         f"{', '.join(missing)}")
    return table


def _names(value, name):
    """A string or a sequence of strings as a list of strings."""
    names = [value] if isinstance(value, str) else sequence(value, name)
    bad = [v for v in names if not isinstance(v, str)]
    if bad:
        raise TypeError(f"{name} must be a column name or a sequence of them, got {bad[0]!r}")
    return names


def _metric_names(table, metrics):
    """The metric columns of a table: the given ones checked, or all of them."""
    known = table.attrs.get("metrics")
    if known is None:   # a table without attrs: columns after "seed" are metrics
        columns = list(table.columns)
        known = columns[columns.index("seed") + 1:] if "seed" in columns else []
    if metrics is None:
        return list(known)
    metrics = _names(metrics, "metrics")
    missing = [m for m in metrics if m not in table.columns]
    if missing:
        raise ValueError(f"the table has no metric column(s) {', '.join(map(repr, missing))}; "
                         f"its metrics are {', '.join(known) or 'none'}")
    return metrics


def _factor_names(table):
    factors = table.attrs.get("factors")
    if factors is None:
        metrics = set(_metric_names(table, None))
        factors = [c for c in table.columns if c != "scenario" and c not in metrics]
    return list(factors)


def _by(table, by):
    by = _names(by, "by")
    missing = [b for b in by if b not in table.columns]
    if missing or not by:
        raise ValueError(f"by must name factor columns of the table ({', '.join(_FIXED[1:])}, "
                         f"parameters), got {by!r}")
    return by


def study_summary(table, metrics=None, by=("controller", "road"), percentiles=(5, 50, 95)):
    """Statistics of each metric per controller and road (or other factors).

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metrics : str or sequence of str, optional
        Metric columns; all by default.
    by : str or sequence of str, optional
        Factor columns to group by; default controller and road.
    percentiles : sequence of float, optional
        Percentiles (0-100) to report besides mean and standard deviation.

    Returns
    -------
    pandas.DataFrame
        Index ``by``; columns ``(metric, statistic)`` with statistics
        ``mean``, ``std``, ``p<q>`` and ``n``.

    Raises
    ------
    ValueError
        For an unknown metric or factor, or a percentile outside [0, 100].
    """
    import pandas as pd

    table = _check_table(table)
    metrics, by = _metric_names(table, metrics), _by(table, by)
    qs = [real(q, "percentiles", low=0.0, high=100.0)
          for q in sequence(percentiles, "percentiles")]
    grouped = table.groupby(by, observed=True, sort=True)
    frames = {}
    for m in metrics:
        column = grouped[m]
        stats = {"mean": column.mean(), "std": column.std()}
        for q in qs:
            stats[f"p{q:g}"] = column.quantile(q / 100.0)
        stats["n"] = column.count()
        frames[m] = pd.DataFrame(stats)
    return pd.concat(frames, axis=1)


def study_ranking(table, metric, by="road", lower_is_better=True):
    """Rank the controllers by the mean of a metric, per road (or other factor).

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metric : str
        Metric column.
    by : str or sequence of str, optional
        Factor columns to rank within; default ``"road"``.
    lower_is_better : bool, optional
        Rank 1 is the smallest mean (default) or the largest.

    Returns
    -------
    pandas.DataFrame
        Index controller, one column per value of ``by``, values the rank
        (1 = best), plus ``mean_rank``; sorted by ``mean_rank``.

    Raises
    ------
    ValueError
        For an unknown metric or factor.
    """
    metric = _metric_names(_check_table(table), [metric])[0]
    by = _by(table, by)
    means = table.groupby([*by, "controller"], observed=True)[metric].mean()
    ranks = means.groupby(level=list(range(len(by))), observed=True).rank(
        ascending=bool(lower_is_better), method="min")
    out = ranks.unstack(level=list(range(len(by))))
    out["mean_rank"] = out.mean(axis=1)
    return out.sort_values("mean_rank")


def study_improvement(table, baseline="passive", metrics=None, by=("controller", "road")):
    """Mean change of each metric against a baseline controller, in percent.

    Each scenario is paired with the baseline's scenario on the same road,
    speed, seed and parameters (the factors the baseline has: a
    controller's own gains are not matched), and the change
    ``100 (value - baseline) / |baseline|`` (negative: a reduction, as the
    paper prints it) is averaged per group.

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    baseline : str, optional
        Controller label of the baseline; default ``"passive"``.
    metrics : str or sequence of str, optional
        Metric columns; all by default.
    by : str or sequence of str, optional
        Factor columns to average within; default controller and road.

    Returns
    -------
    pandas.DataFrame
        Index ``by`` (the baseline left out), one column per metric.

    Raises
    ------
    ValueError
        If the baseline is not a controller of the table, or for an
        unknown metric or factor.
    """
    table = _check_table(table)
    metrics, by = _metric_names(table, metrics), _by(table, by)
    labels = [str(c) for c in table["controller"].unique()]
    if not isinstance(baseline, str) or baseline not in labels:
        raise ValueError(f"baseline {baseline!r} is not a controller of the study; its "
                         f"controllers are {', '.join(labels)}")
    is_base = (table["controller"] == baseline).to_numpy()
    base, others = table[is_base], table[~is_base]
    keys = [c for c in _factor_names(table)
            if c != "controller" and base[c].notna().any()]
    merged = others.merge(base[[*keys, *metrics]], on=keys, how="left",
                          suffixes=("", " @baseline"))
    for m in metrics:
        reference = merged[f"{m} @baseline"]
        merged[m] = 100.0 * (merged[m] - reference) / reference.abs()
    return merged.groupby(by, observed=True)[metrics].mean()


def _axes(ax, figsize):
    import matplotlib.pyplot as plt
    from matplotlib.axes import Axes

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    if not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes or None, got {type(ax).__name__}")
    return ax.figure, ax


def _plot(fig, ax, artists, legend):
    """The :class:`control.ControlPlot` of a figure with one axes."""
    lines = np.empty((1, 1), dtype=object)
    lines[0, 0] = list(artists)
    axes = np.empty((1, 1), dtype=object)
    axes[0, 0] = ax
    return control.ControlPlot(lines, axes, fig, legend=legend)


def _metric_label(name):
    from ..metrics.registry import get_metric

    try:
        metric = get_metric(name)
    except ValueError:
        return name
    return f"{metric.label} ({metric.unit})" if metric.unit else metric.label


def _categories(series):
    if hasattr(series, "cat"):
        present = set(series.dropna().unique())
        return [c for c in series.cat.categories if c in present]
    return sorted(series.dropna().unique())


def plot_study_boxes(table, metric, by="road", ax=None):
    """Box plots of a metric per controller, grouped by road (or another factor).

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metric : str
        Metric column.
    by : str, optional
        Factor along the x axis; default ``"road"``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure by default.

    Returns
    -------
    control.ControlPlot
        With ``axes`` of shape ``(1, 1)``, ``figure``, ``legend`` (one
        entry per controller) and ``lines`` of shape ``(1, 1)``:
        ``lines[0, 0]`` is the list of the boxes (patches), controller by
        controller, each in the order of the groups it has. Each
        controller is drawn in its colour (:func:`mrcontrol.analysis.controller_color`
        of its label).

    Raises
    ------
    ValueError
        For an unknown metric or factor, or a table without a study's
        columns.
    TypeError
        If ``table`` is not a DataFrame or ``ax`` not an Axes.
    """
    from matplotlib.patches import Patch

    metric = _metric_names(_check_table(table), [metric])[0]
    by = _by(table, by)[0]
    groups, controllers = _categories(table[by]), _categories(table["controller"])
    fig, ax = _axes(ax, (max(5.0, 1.2 * len(groups) * max(1, len(controllers)) ** 0.5), 4.0))
    width = 0.8 / max(1, len(controllers))
    handles, boxes = [], []
    for j, controller in enumerate(controllers):
        rows = table[table["controller"] == controller]
        data = [rows.loc[rows[by] == g, metric].dropna().to_numpy() for g in groups]
        keep = [k for k, d in enumerate(data) if d.size]
        positions = np.arange(len(groups))[keep] + (j - (len(controllers) - 1) / 2) * width
        color = controller_color(str(controller))
        drawn = ax.boxplot([data[k] for k in keep], positions=positions, widths=0.9 * width,
                           patch_artist=True, manage_ticks=False,
                           boxprops={"facecolor": color, "alpha": 0.6},
                           medianprops={"color": "black"}, flierprops={"markersize": 3})
        boxes += drawn["boxes"]
        handles.append(Patch(facecolor=color, alpha=0.6, label=str(controller)))
    ax.set_xticks(np.arange(len(groups)), [str(g) for g in groups])
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_xlabel(by)
    ax.set_ylabel(_metric_label(metric))
    legend = ax.legend(handles=handles, fontsize="small")
    ax.grid(True, axis="y", alpha=0.3)
    return _plot(fig, ax, boxes, legend)


def plot_study_speed(table, metric, road=None, ax=None, percentiles=(5, 95)):
    """A metric against speed: the mean per controller and road, with a percentile band.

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
        With ``axes`` of shape ``(1, 1)``, ``figure``, ``legend`` and
        ``lines`` of shape ``(1, 1)``: ``lines[0, 0]`` is the list of the
        mean curves (one per controller and road). Each controller is
        drawn in its colour (:func:`mrcontrol.analysis.controller_color` of its
        label), each road in its own line style.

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
    fig, ax = _axes(ax, (6.0, 4.0))
    styles = ["-", "--", ":", "-."]
    lines = []
    for controller in _categories(rows["controller"]):
        color = controller_color(str(controller))
        for k, name in enumerate(roads):
            part = rows[(rows["controller"] == controller) & (rows["road"] == name)]
            if part.empty:
                continue
            grouped = part.groupby("speed")[metric]
            mean = grouped.mean()
            label = str(controller) if len(roads) == 1 else f"{controller}, {name}"
            lines += ax.plot(mean.index, mean.to_numpy(), styles[k % 4], color=color,
                             marker="o", markersize=3, label=label)
            if percentiles is not None:
                low, high = (grouped.quantile(q / 100.0) for q in percentiles)
                ax.fill_between(mean.index, low.to_numpy(), high.to_numpy(), color=color,
                                alpha=0.15, linewidth=0)
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel(_metric_label(metric))
    legend = ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return _plot(fig, ax, lines, legend)

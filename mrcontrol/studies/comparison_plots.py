"""Figures of a comparison: the time histories overlaid, the change of each metric as bars."""

from __future__ import annotations

import control
import numpy as np

from ..analysis.plotting import axes_grid, controller_styles, figure_legend, plot_responses
from ..blocks.checks import sequence

__all__ = ["plot_comparison", "plot_improvements"]


def _comparison(result):
    # a Comparison (duck-typed: comparison.py imports this module for its methods)
    if not (hasattr(result, "table") and hasattr(result, "responses")):
        raise TypeError(f"result must be a Comparison, got {type(result).__name__}")
    return result


def plot_comparison(result, signals=("x_r", "a_p", "x_p"), **kwargs):
    """Overlay the time histories of a comparison.

    Parameters
    ----------
    result : Comparison
        Result of :func:`mrcontrol.compare`.
    signals : sequence of str, optional
        Signals to draw, one per row.
    **kwargs
        Passed to :func:`mrcontrol.plot_responses` (``title``, ``figsize``,
        ``ax``).

    Returns
    -------
    control.ControlPlot
        As :func:`mrcontrol.plot_responses`: one row per signal, every
        controller in its colour (:func:`mrcontrol.analysis.controller_color`).
    """
    result = _comparison(result)
    kwargs.setdefault("title", str(result.table.title))
    return plot_responses(result.responses, signals, **kwargs)


def plot_improvements(result, metrics=None, ax=None):
    """Bar chart of every controller's change (%) against the baseline.

    Parameters
    ----------
    result : Comparison
        Result of :func:`mrcontrol.compare` with a baseline.
    metrics : sequence of str, optional
        Metric keys; all of the table's by default.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; by default a new figure with constrained layout and
        the legend right of the axes.

    Returns
    -------
    control.ControlPlot
        ``lines`` of shape ``(1, 1)`` holding the list of
        :class:`matplotlib.container.BarContainer` (one per controller, in
        its colour), ``axes`` of shape ``(1, 1)``, ``figure`` and ``legend``.
        (Earlier versions returned the axes.)

    Raises
    ------
    ValueError
        If the comparison has no baseline or a metric is not in its table.
    """
    table = _comparison(result).table
    if table.baseline is None:
        raise ValueError("the comparison has no baseline")
    metrics = list(table.metrics) if metrics is None else (
        [metrics] if isinstance(metrics, str) else sequence(metrics, "metrics"))
    unknown = [m for m in metrics if m not in table.metrics]
    if not metrics or unknown:
        raise ValueError(f"metrics must be keys of the table ({', '.join(table.metrics)}), "
                         f"got {unknown or metrics!r}")
    others = [c for c in table.columns if c != table.baseline]
    fig, axes, made_here = axes_grid(
        ax, 1, 1, (max(6.0, 0.9 * len(metrics) * len(others) ** 0.5) + 1.8, 4.2))
    ax = axes[0, 0]
    styles = controller_styles(others)
    width = 0.8 / max(len(others), 1)
    x = np.arange(len(metrics))
    bars = []
    for k, name in enumerate(others):
        change = table.improvement(name)
        bars.append(ax.bar(x + (k - (len(others) - 1) / 2) * width,
                           [change[m] for m in metrics], width, label=name,
                           color=styles[name]["color"]))
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xticks(x, [table.labels[m] for m in metrics], rotation=30, ha="right",
                  fontsize="small")
    ax.set_ylabel(f"change vs {table.baseline} (%)\n(negative is better)")
    ax.grid(True, axis="y", alpha=0.3)
    lines = np.empty((1, 1), dtype=object)
    lines[0, 0] = bars
    return control.ControlPlot(lines, axes, fig, legend=figure_legend(fig, axes, made_here))

"""Figures: membership functions, control surface and rule table.

Each returns a :class:`control.ControlPlot` of one axes (``lines`` and
``axes`` of shape ``(1, 1)``), drawn in ``ax`` or in a new figure with
constrained layout.
"""

import control
import numpy as np

from ..blocks.checks import integer

__all__ = ["plot_membership", "plot_surface", "plot_rule_table"]


def _check(value, kind, argument):
    """``value`` if it is a ``kind`` (checked before any figure is made)."""
    if not isinstance(value, kind):
        raise TypeError(f"{argument} must be a {kind.__name__}, got {type(value).__name__}")
    return value


def _axes(ax, projection=None):
    import matplotlib.pyplot as plt
    from matplotlib.axes import Axes

    if ax is not None:
        if not isinstance(ax, Axes):
            raise TypeError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
        return ax
    fig = plt.figure(layout="constrained")
    return fig.add_subplot(111, projection=projection)


def _plot(ax, artists):
    """The :class:`control.ControlPlot` of one axes holding ``artists``."""
    lines, axes = np.empty((1, 1), dtype=object), np.empty((1, 1), dtype=object)
    lines[0, 0], axes[0, 0] = list(artists), ax
    return control.ControlPlot(lines, axes, ax.figure)


def plot_membership(variable, ax=None, n=801, label_terms=True):
    """Plot the membership functions of a linguistic variable (like the paper's Fig. 4).

    Parameters
    ----------
    variable : LinguisticVariable
    ax : matplotlib.axes.Axes, optional
        Axes to draw in (default: a new figure).
    n : int, optional
        Plot points (the piecewise-linear breakpoints are always included).
    label_terms : bool, optional
        Write each term's label above its peak (default True).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` one line per term (in the variable's order),
        ``axes[0, 0]`` the axes; no legend (the terms are written on the
        curves). (Earlier versions returned the axes.)
    """
    from .variables import LinguisticVariable

    _check(variable, LinguisticVariable, "variable")
    n = integer(n, "n", low=2, high=100_000)
    ax = _axes(ax)
    lo, hi = variable.universe
    x = np.union1d(np.linspace(lo, hi, n), variable.knots())
    lines = []
    for label, mf in variable.terms.items():
        mu = mf(x)
        (line,) = ax.plot(x, mu, label=label)
        lines.append(line)
        if label_terms:
            k = int(np.argmax(mu))
            ax.text(x[k], min(mu[k], 1.0) + 0.04, label, ha="center", va="bottom",
                    color=line.get_color())
    ax.set_xlim(lo, hi)
    ax.set_ylim(0.0, 1.15)
    ax.set_xlabel(variable.name)
    ax.set_ylabel("membership")
    return _plot(ax, lines)


def plot_surface(system, kind="3d", n=61, ax=None, cmap="coolwarm", levels=15):
    """Control surface of a two-input, single-output system.

    Parameters
    ----------
    system : MamdaniSystem
        Two inputs, one output.
    kind : {'3d', 'contour'}, optional
        Surface plot or filled contour (default ``'3d'``).
    n : int, optional
        Grid points per input (default 61).
    ax : matplotlib.axes.Axes, optional
        Axes (3-D axes for ``'3d'``); default: a new figure.
    cmap : str, optional
        Colour map.
    levels : int, optional
        Contour levels (``'contour'`` only).

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` the surface (or the filled contour set),
        ``axes[0, 0]`` the axes. (Earlier versions returned the axes.)

    Raises
    ------
    ValueError
        If `kind` is unknown or the system is not 2-in / 1-out.
    """
    from .inference import MamdaniSystem

    _check(system, MamdaniSystem, "system")
    if kind not in ("3d", "contour"):
        raise ValueError(f"kind must be '3d' or 'contour', got {kind!r}")
    n = integer(n, "n", low=2, high=2_000)
    if len(system.inputs) != 2 or len(system.outputs) != 1:
        raise ValueError("plot_surface needs a system with 2 inputs and 1 output")
    (x0, x1), (y0, y1) = system.inputs[0].universe, system.inputs[1].universe
    gx, gy = np.meshgrid(np.linspace(x0, x1, int(n)), np.linspace(y0, y1, int(n)))
    z = system.evaluate(gx, gy)
    if kind == "3d":
        ax = _axes(ax, projection="3d")
        artist = ax.plot_surface(gx, gy, z, cmap=cmap, linewidth=0, antialiased=True)
        ax.set_zlabel(system.outputs[0].name)
    else:
        ax = _axes(ax)
        artist = ax.contourf(gx, gy, z, levels=levels, cmap=cmap)
        ax.figure.colorbar(artist, ax=ax, label=system.outputs[0].name)
    ax.set_xlabel(system.inputs[0].name)
    ax.set_ylabel(system.inputs[1].name)
    return _plot(ax, [artist])


def plot_rule_table(system, ax=None, cmap="coolwarm"):
    """Render the rule table of a two-input system as a coloured grid (like Table 2).

    Rows are the first input's terms, columns the second's; each cell shows
    the output label and is coloured by the output term's index.

    Parameters
    ----------
    system : MamdaniSystem
        Two inputs whose rules are AND combinations of one term of each.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in (default: a new figure).
    cmap : str, optional
        Colour map of the output terms.

    Returns
    -------
    control.ControlPlot
        ``lines[0, 0]`` the image of the table, ``axes[0, 0]`` the axes
        (its ``texts`` are the cells' labels). (Earlier versions
        returned the axes.)
    """
    from .inference import MamdaniSystem

    _check(system, MamdaniSystem, "system")
    if len(system.inputs) != 2 or len(system.outputs) != 1:
        raise ValueError("plot_rule_table needs a system with 2 inputs and 1 output")
    rows, cols, out = system.inputs[0], system.inputs[1], system.outputs[0]
    table = system.rules.to_table(rows.name, rows.labels, cols.name, cols.labels, out.name)
    index = np.array([[np.nan if c is None else out.labels.index(c) for c in row]
                      for row in table])
    ax = _axes(ax)
    image = ax.imshow(index, cmap=cmap, vmin=0, vmax=len(out.labels) - 1, aspect="auto")
    for i, row in enumerate(table):
        for j, c in enumerate(row):
            ax.text(j, i, "" if c is None else c, ha="center", va="center")
    ax.set_xticks(range(len(cols.labels)), cols.labels)
    ax.set_yticks(range(len(rows.labels)), rows.labels)
    ax.set_xlabel(cols.name)
    ax.set_ylabel(rows.name)
    ax.set_title(f"{out.name} rules")
    return _plot(ax, [image])

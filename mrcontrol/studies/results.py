"""Summaries and plots of a study's table (:func:`mrcontrol.study`).

Every helper takes the tidy table a study returns (or
:func:`mrcontrol.read_study` reads): statistics per group of scenarios,
rankings and the paired change against a baseline controller; their plots
are in :mod:`.result_plots`.

By default every factor that the study varies -- controller, road, speed,
listed parameter values; not the seed, nor a parameter drawn per seed -- is
a grouping column, so that no summary pools scenarios of different speeds
or parameter values.
"""

from __future__ import annotations

import numpy as np

from ..blocks.checks import real, sequence

__all__ = ["study_summary", "study_ranking", "study_improvement"]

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
    if table.empty:
        raise ValueError("table has no rows: a study's table holds one row per scenario")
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
    import pandas as pd

    if metrics is None:
        metrics = list(known)
    else:
        metrics = _names(metrics, "metrics")
        missing = [m for m in metrics if m not in table.columns]
        if missing:
            raise ValueError(f"the table has no metric column(s) "
                             f"{', '.join(map(repr, missing))}; its metrics are "
                             f"{', '.join(known) or 'none'}")
    text = [m for m in metrics if not pd.api.types.is_numeric_dtype(table[m])]
    if text:
        raise TypeError(f"table: metric column {text[0]!r} must hold numbers, got "
                        f"{table[text[0]].dtype} values")
    return metrics


def _factor_names(table):
    factors = table.attrs.get("factors")
    if factors is None:
        metrics = set(_metric_names(table, None))
        factors = [c for c in table.columns if c != "scenario" and c not in metrics]
    return list(factors)


def _drawn(table, name):
    """Whether a parameter column is drawn per seed: one value per seed, wherever it acts."""
    rows = table[["seed", name]].dropna()
    return not rows.empty and bool((rows.groupby("seed")[name].nunique() == 1).all())


def _design_factors(table):
    """The factors a study varies, in order: its default grouping columns.

    ``controller`` and ``road`` always; then each other factor with more
    than one value that is not the seed or a parameter drawn per seed.
    """
    out = []
    for name in _factor_names(table):
        if name in ("controller", "road"):
            out.append(name)
        elif name not in ("scenario", "seed") and name in table.columns \
                and table[name].nunique() > 1 and not _drawn(table, name):
            out.append(name)
    return out


def _own_factors(table, factors):
    """Of ``factors``, those that some controller lacks (its column empty there)."""
    acts = table.groupby("controller", observed=True)[factors].count() > 0
    return [f for f in factors if f != "controller" and not acts[f].all()]


def _by(table, by, refused=()):
    """``by`` as a list of factor columns (not metrics, nor one of ``refused``)."""
    if by is None:
        return _design_factors(table)
    by = _names(by, "by")
    metrics = set(_metric_names(table, None))
    wrong = [b for b in by if b not in table.columns or b in metrics or b in refused]
    if wrong or not by:
        factors = [c for c in _factor_names(table) if c not in refused and c != "scenario"]
        raise ValueError(f"by must name factor columns of the table ({', '.join(factors)}), "
                         f"got {by!r}")
    return by


def study_summary(table, metrics=None, by=None, percentiles=(5, 50, 95)):
    """Statistics of each metric per group of scenarios that differ only in their seed.

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metrics : str or sequence of str, optional
        Metric columns; all by default.
    by : str or sequence of str, optional
        Factor columns to group by; by default every factor the study
        varies (controller, road, and speed and listed parameters where
        they have several values), so that ``n`` counts seeds.
    percentiles : sequence of float, optional
        Percentiles (0-100) to report besides mean and standard deviation.

    Returns
    -------
    pandas.DataFrame
        Index ``by`` (empty -- NaN -- where a factor does not act on a
        group, e.g. the speed of a road not driven at one); columns
        ``(metric, statistic)`` with statistics ``mean``, ``std``,
        ``p<q>`` and ``n``; ``std`` is NaN (undefined) for a group of
        one scenario (``n`` = 1).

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
    grouped = table.groupby(by, observed=True, sort=True, dropna=False)
    frames = {}
    for m in metrics:
        column = grouped[m]
        stats = {"mean": column.mean(), "std": column.std()}
        for q in qs:
            stats[f"p{q:g}"] = column.quantile(q / 100.0)
        stats["n"] = column.count()
        frames[m] = pd.DataFrame(stats)
    return pd.concat(frames, axis=1)


def study_ranking(table, metric, by=None, lower_is_better=True):
    """Rank the controllers by the mean of a metric, per road and speed (or other factors).

    Parameters
    ----------
    table : pandas.DataFrame
        A study's table.
    metric : str
        Metric column.
    by : str or sequence of str, optional
        Factor columns to rank within; by default every factor the study
        varies that acts on every controller (road, speed, listed plant
        parameters), not the controller or a controller's own gains.
    lower_is_better : bool, optional
        Rank 1 is the smallest mean (default) or the largest.

    Returns
    -------
    pandas.DataFrame
        Index controller, one column per value of ``by``, values the rank
        (1 = best), plus ``mean_rank`` (``("mean_rank", "")`` where ``by``
        has several factors); sorted by ``mean_rank``.

    Raises
    ------
    ValueError
        For an unknown metric or factor, or ``by`` naming the controller
        (the ranked factor) or a metric.
    TypeError
        If ``lower_is_better`` is not True or False.
    """
    metric = _metric_names(_check_table(table), [metric])[0]
    if by is None:
        design = _design_factors(table)
        own = _own_factors(table, design)
        by = [f for f in design if f != "controller" and f not in own]
    else:
        by = _by(table, by, refused=("controller",))
    if not isinstance(lower_is_better, (bool, np.bool_)):
        raise TypeError(f"lower_is_better must be True or False, got {lower_is_better!r}")
    means = table.groupby([*by, "controller"], observed=True, dropna=False)[metric].mean()
    ranks = means.groupby(level=list(range(len(by))), observed=True, dropna=False).rank(
        ascending=bool(lower_is_better), method="min")
    out = ranks.unstack(level=list(range(len(by))))
    key = "mean_rank" if out.columns.nlevels == 1 else \
        ("mean_rank", *[""] * (out.columns.nlevels - 1))
    out[key] = out.mean(axis=1)
    return out.sort_values(key)


def study_improvement(table, baseline="passive", metrics=None, by=None):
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
        Factor columns to average within; by default every factor the
        study varies (as :func:`study_summary`).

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
    return merged.groupby(by, observed=True, dropna=False)[metrics].mean()

"""Scenarios and chunks of a study, and the function that runs one chunk.

The scenarios of a study are enumerated without being stored: a *group* is
one controller on one road, its scenarios the product of the factors that
act on it (speeds if the road has one, the parameter lists that the
controller's loop has, the seeds if the road or a parameter draw is
random), numbered in row-major order, seed fastest. A factor that does not
act on a group is not multiplied in, and its column is empty (NaN/<NA>)
there. A *chunk* is a run of consecutive scenarios of one group: one closed
loop, one :func:`mrcontrol.simulate_batch` call, described by four integers.

Chunks are sized by their estimated cost, so that workers finish together:
a scenario costs the relative cost of its controller's loop on its engine
(:data:`RELATIVE_COSTS`, passive = 1; every scenario of a study has the
same number of steps), and each group is cut into chunks of about one
``1 / TARGET_CHUNKS`` of the study's cost (no more than ``chunk_size``
scenarios, no fewer than 8 unless the group is smaller). The layout
depends on the spec, the chunk size and the engine alone -- never on the
number of workers -- so a rerun finds the same chunks and resumes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .builders import ROAD_KINDS, build_loop, build_road, draw_parameter, loop_parameters

__all__ = ["Group", "study_plan", "study_chunks", "chunk_costs", "run_chunk", "factor_columns",
           "RELATIVE_COSTS", "TARGET_CHUNKS"]

# Smallest padded batch of the JAX engine (chunks are padded to a power of two,
# so that few batch shapes are compiled), and fewest scenarios of a chunk cut
# from a larger group.
_MIN_PADDED = 8

#: Relative cost of one scenario-step of a controller's closed loop, per engine
#: (the passive car = 1), by registry name; ``"default"`` for any other
#: controller. Measured by ``python benchmarks/bench_study.py --part costs``
#: (numpy: 1 s scenarios on ISO C, the road's generation included).
RELATIVE_COSTS = {
    "numpy": {"passive": 1.0, "constant_0A": 2.0, "constant_max": 2.0, "fuzzy": 4.8,
              "default": 3.3},
    "jax": {"passive": 1.0, "constant_0A": 1.0, "constant_max": 1.0, "fuzzy": 1.5,
            "default": 1.1},
}

#: Chunks a study is cut into when its cost allows (``chunk_size`` caps their
#: scenarios): enough that a few workers each get several, and finish together.
TARGET_CHUNKS = 32


@dataclass(frozen=True)
class Group:
    """The scenarios of one controller on one road (see the module docstring).

    Attributes
    ----------
    controller, road : int
        Indices into the spec's controllers and roads.
    offset : int
        Number of the group's first scenario in the study.
    axes : tuple of (str, tuple)
        The factors multiplied in, in order: ``"speed"``, parameter names,
        ``"seed"``.
    draws : tuple of int
        Indices of the spec's distribution parameters that this group draws.
    """

    controller: int
    road: int
    offset: int
    axes: tuple
    draws: tuple

    @property
    def shape(self):
        """Number of values of each axis."""
        return tuple(len(values) for _, values in self.axes)

    @property
    def size(self):
        """Number of scenarios."""
        return math.prod(self.shape)


def factor_columns(spec):
    """Factor columns of a study's table, in order.

    Parameters
    ----------
    spec : StudySpec

    Returns
    -------
    list of str
        ``controller``, ``road``, ``speed``, the parameter names, ``seed``.
    """
    return ["controller", "road", "speed", *(p.name for p in spec.params), "seed"]


@functools.lru_cache(maxsize=16)
def study_plan(spec):
    """The groups of a study (cached per spec).

    Parameters
    ----------
    spec : StudySpec

    Returns
    -------
    tuple of Group
    """
    groups, offset = [], 0
    for ci, controller in enumerate(spec.controllers):
        keys = loop_parameters(build_loop(controller, spec.damper))
        lists = [(p.name, p.values) for p in spec.params
                 if p.values is not None and p.name in keys]
        draws = tuple(k for k, p in enumerate(spec.params)
                      if p.distribution is not None and p.name in keys)
        for ri, road in enumerate(spec.roads):
            kind = ROAD_KINDS[road.kind]
            axes = [("speed", spec.speeds)] if kind.speed else []
            axes += lists
            if kind.random or draws:
                axes.append(("seed", spec.seeds))
            group = Group(ci, ri, offset, tuple(axes), draws)
            groups.append(group)
            offset += group.size
    return tuple(groups)


@functools.lru_cache(maxsize=16)
def _engines(spec):
    """The engine each controller of a study runs on (cached per spec)."""
    from ..engine.graph import system_graph
    from ..engine.prepare import choose_engine

    return tuple(choose_engine(spec.engine, system_graph(build_loop(c, spec.damper)))
                 for c in spec.controllers)


@functools.lru_cache(maxsize=16)
def _scenario_costs(spec):
    """Relative cost of one scenario of each group (see :data:`RELATIVE_COSTS`)."""
    engines = _engines(spec)
    out = []
    for group in study_plan(spec):
        table = RELATIVE_COSTS.get(engines[group.controller], RELATIVE_COSTS["numpy"])
        name = spec.controllers[group.controller].name
        out.append(float(table.get(name, table["default"])))
    return tuple(out)


def study_chunks(spec, chunk_size, target=TARGET_CHUNKS):
    """The chunks of a study: ``(group, start, stop, padded)`` tuples.

    Each group is cut into chunks of about equal estimated cost (see the
    module docstring): ``min(cost / target, chunk_size x cheapest scenario)``
    each, so that an expensive controller's chunks hold fewer scenarios.
    On the numpy engine a group is cut into equal parts; on the JAX engine
    into chunks of a power of two (the last one padded), so that a worker
    compiles few batch shapes.

    Parameters
    ----------
    spec : StudySpec
    chunk_size : int
        Most scenarios per chunk.
    target : int, optional
        Number of chunks aimed at where ``chunk_size`` allows more scenarios
        per chunk (:data:`TARGET_CHUNKS`).

    Returns
    -------
    list of tuple of int
        ``padded`` is the batch size run on the JAX engine: the chunk's
        size rounded up to a power of two (at least 8, at most
        ``chunk_size``), so that a worker compiles few shapes.
    """
    groups, costs = study_plan(spec), _scenario_costs(spec)
    engines = _engines(spec)
    total = sum(g.size * c for g, c in zip(groups, costs))
    per_chunk = min(total / target, chunk_size * min(costs, default=1.0))
    chunks = []
    for gi, (group, cost) in enumerate(zip(groups, costs)):
        ideal = max(_MIN_PADDED, per_chunk / cost)
        if engines[group.controller] == "jax":
            length = min(chunk_size, group.size, 1 << (int(ideal).bit_length() - 1))
            bounds = list(range(0, group.size, length)) + [group.size]
        else:
            # no piece of fewer than _MIN_PADDED scenarios unless chunk_size forces it
            pieces = max(math.ceil(group.size / chunk_size),
                         min(round(group.size / ideal), group.size // _MIN_PADDED), 1)
            bounds = [k * group.size // pieces for k in range(pieces + 1)]
        for start, stop in zip(bounds[:-1], bounds[1:]):
            padded = min(chunk_size, max(_MIN_PADDED, 1 << (stop - start - 1).bit_length()))
            chunks.append((gi, start, stop, max(padded, stop - start)))
    return chunks


def chunk_costs(spec, chunks):
    """Estimated relative cost of each chunk (scenarios x :data:`RELATIVE_COSTS`).

    Parameters
    ----------
    spec : StudySpec
    chunks : list of tuple of int
        From :func:`study_chunks`.

    Returns
    -------
    numpy.ndarray
        One cost per chunk, in units of one passive scenario.
    """
    costs = _scenario_costs(spec)
    return np.array([(stop - start) * costs[gi] for gi, start, stop, _ in chunks], dtype=float)


def _factors(spec, group, start, stop):
    """Columns of the factors of scenarios ``start:stop`` of a group."""
    count = stop - start
    index = np.unravel_index(np.arange(start, stop), group.shape) if group.axes else ()
    values = {name: np.asarray(vals)[idx] for (name, vals), idx in zip(group.axes, index)}
    columns = {"scenario": np.arange(start, stop, dtype=np.int64) + group.offset,
               "controller": [spec.controllers[group.controller].label] * count,
               "road": [spec.roads[group.road].label] * count,
               "speed": values.get("speed", np.full(count, np.nan))}
    for p in spec.params:
        columns[p.name] = values.get(p.name, np.full(count, np.nan)).astype(float)
    seeds = values.get("seed")
    columns["seed"] = np.full(count, -1, dtype=np.int64) if seeds is None else seeds
    return columns


def run_chunk(spec, chunk):
    """Simulate one chunk and reduce it to its rows of the study's table.

    Runs where the chunk is sent (in-process or on a dask worker): the loop
    and roads are rebuilt from the spec, the chunk runs as one
    :func:`mrcontrol.simulate_batch` call with per-scenario roads and
    parameter arrays.

    Parameters
    ----------
    spec : StudySpec
    chunk : tuple of int
        ``(group, start, stop, padded)`` from :func:`study_chunks`.

    Returns
    -------
    pandas.DataFrame
        One row per scenario: ``scenario``, the factor columns (seed ``-1``
        where none applies) and one column per metric.
    """
    import pandas as pd

    from ..engine.batch import simulate_batch
    from ..engine.graph import system_graph
    from ..engine.prepare import choose_engine

    gi, start, stop, padded = chunk
    group = study_plan(spec)[gi]
    columns = _factors(spec, group, start, stop)
    loop = build_loop(spec.controllers[group.controller], spec.damper)
    engine = choose_engine(spec.engine, system_graph(loop))
    count = stop - start
    size = padded if engine == "jax" else count
    pad = np.concatenate([np.arange(count), np.full(size - count, count - 1)])
    defaults = loop_parameters(loop)
    params = {}
    for p in spec.params:
        if p.values is not None and len(p.values) == 1 and p.name in defaults:
            params[p.name] = p.values[0]
        elif p.values is not None and p.name in defaults:
            params[p.name] = columns[p.name][pad]
    for k in group.draws:
        p = spec.params[k]
        columns[p.name] = np.array([draw_parameter(p, s, defaults[p.name])
                                    for s in columns["seed"]])
        params[p.name] = columns[p.name][pad]
    road_spec = spec.roads[group.road]
    kind = ROAD_KINDS[road_spec.kind]
    if kind.speed or kind.random:
        roads = [build_road(road_spec, float(columns["speed"][i]), int(columns["seed"][i]))
                 for i in pad]
    else:
        roads = build_road(road_spec, None, None)
    per_scenario = isinstance(roads, list) or any(isinstance(v, np.ndarray)
                                                  for v in params.values())
    response = simulate_batch(loop, roads, spec.duration, params=params, engine=engine,
                              dt=spec.dt, step=spec.step, n=None if per_scenario else size)
    columns.update(evaluate_study_metrics(response, spec.metrics, count))
    return pd.DataFrame(columns)


def evaluate_study_metrics(response, names, count):
    """``{name: values}`` of registry metrics for the first ``count`` traces.

    The one place where a study calls the metric registry
    (:func:`mrcontrol.evaluate_metrics`).
    """
    from ..metrics.registry import evaluate_metrics

    out = {}
    for name, value in evaluate_metrics(response, names).items():
        value = np.atleast_1d(np.asarray(value, dtype=float))
        out[name] = np.broadcast_to(value, (max(count, value.size),))[:count].copy()
    return out

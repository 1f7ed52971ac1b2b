"""Studies: controller x road x speed x parameter x seed sweeps as tidy tables.

:func:`study` (or :func:`run_study` on a :class:`~mrcontrol.StudySpec`)
enumerates the scenarios of a study, runs them in chunks -- each chunk
scenarios of one controller on one road, one :func:`mrcontrol.simulate_batch`
call, sized by its estimated cost so that workers finish together
(:func:`mrcontrol.studies.plan.study_chunks`) -- in-process or on a
``dask.distributed`` cluster, and returns one row per scenario. With
``output=`` each finished chunk is written to disk at once
(:mod:`mrcontrol.studies.store`), and a rerun of the same study skips the
chunks already there, so an interrupted study resumes.

On a cluster each chunk is one task, described by the (picklable) spec and
four integers; the worker rebuilds the loop and roads, and JAX's compiled
function is cached per worker process, so each worker compiles once per
controller and batch shape. A task that fails is retried (``retries=``), and
the chunks of a worker that dies are rescheduled by dask.
"""

from __future__ import annotations

import math
import sys
import uuid

import numpy as np

from .. import config
from ..blocks.checks import file_path, integer, positive
from ..engine.guards import check_work
from ..model.signals import STATE_NAMES
from .plan import chunk_costs, factor_columns, run_chunk, study_chunks, study_plan
from .progress import progress_bar
from .spec import DEFAULT_STUDY_METRICS, StudySpec
from .store import MANIFEST, StudyOutput, read_manifest, read_parts

__all__ = ["study", "run_study", "read_study"]

# Not exported from mrcontrol: ``add_study_parser`` and ``study_command`` are for
# ``mrcontrol.cli``; ``DEFAULT_CHUNK_SIZE`` and ``tidy_table`` for the package.

#: Scenarios per chunk when none is given.
DEFAULT_CHUNK_SIZE = 256


def study(controllers, roads=None, speeds=(20.0,), params=None, seeds=(0,), duration=4.0,
          metrics=DEFAULT_STUDY_METRICS, client=None, chunk_size=DEFAULT_CHUNK_SIZE,
          output=None, damper=None, engine=None, progress=None, *, dt=1e-3, step=None,
          overwrite=False, retries=3, connect_timeout=10.0, on_chunk=None):
    """Run a study: every combination of the factors, one row per scenario.

    Parameters
    ----------
    controllers : str, list, dict or StudySpec
        Registry names, ``{"name": ..., "label": ..., **kwargs}`` dicts or
        ``{label: {...}}`` (see :class:`mrcontrol.StudySpec`); or a whole
        spec, in which case the other study arguments must be left out.
    roads : dict or list of dicts
        Road descriptions, e.g. ``{"kind": "iso8608", "class": "C"}``,
        ``{"kind": "paper_step"}``, ``{"kind": "measured", "distance": [...],
        "height": [...]}``.
    speeds : sequence of float, optional
        Speeds (m/s) of the roads driven at a speed.
    params : dict, optional
        python-control parameters: a number, a list (a factor), or a
        distribution ``{"distribution": "uniform", "relative": 0.2}``
        drawn per seed.
    seeds : int or sequence of int, optional
        Seeds of random roads and parameter draws; ``n`` means ``range(n)``.
    duration : float, optional
        Simulated time (s).
    metrics : sequence of str, optional
        Metric names of :mod:`mrcontrol.metrics.registry`.
    client : dask.distributed.Client or str, optional
        A client, or a scheduler address (``"tcp://host:8786"``); ``None``
        runs in-process.
    chunk_size : int, optional
        Most scenarios per chunk (one batch); memory grows with it, not
        with the study.
    output : str or os.PathLike, optional
        Directory of Parquet parts (``"results.parquet"``); finished chunks
        are written at once and a rerun resumes.
    damper : str, dict or ChoiPolynomialDamper, optional
        Damper description (``"paper"``, ``{"kind": "choi", ...}``).
    engine : {None, "numpy", "jax"}, optional
        Simulation engine.
    progress : bool, optional
        Show a progress bar; ``None`` shows it on an interactive terminal.
    dt, step : float, optional
        Output sample period and integration step (s).
    overwrite : bool, optional
        Replace what ``output`` holds instead of resuming or refusing.
    retries : int, optional
        Retries of a failed chunk on a cluster.
    connect_timeout : float, optional
        Seconds to wait for a scheduler given by its address.
    on_chunk : callable, optional
        Called as ``on_chunk(index, rows)`` after each chunk is recorded
        (written to ``output`` when one is given), with the chunk's number
        and its rows as a table with the study's columns; chunks arrive in
        the order they finish. An exception it raises stops the study
        (with ``output``, a rerun resumes after the chunks recorded).

    Returns
    -------
    pandas.DataFrame
        Columns ``scenario``, ``controller``, ``road`` (categorical, in the
        spec's order), ``speed``, one per parameter, ``seed`` (nullable
        integer), one per metric; a factor that does not act on a scenario
        is empty there. ``attrs`` holds the ``factors`` and ``metrics``,
        and, with ``output``, ``chunks`` (the study's number of chunks) and
        ``reused_chunks`` (those found finished in ``output`` and not run
        again).

    Raises
    ------
    ValueError
        For an invalid study (see :class:`mrcontrol.StudySpec`), or an
        output that holds another study.
    TypeError
        For an argument of the wrong type (the message names it).
    ConnectionError
        If no scheduler answers at ``client`` within ``connect_timeout``.
    RuntimeError
        If a chunk fails (the message names it).

    Examples
    --------
    >>> import mrcontrol
    >>> table = mrcontrol.study(["passive", "skyhook"], {"kind": "iso8608", "class": "C"},
    ...                         speeds=[10.0, 20.0], seeds=2, duration=0.5, engine="numpy",
    ...                         metrics=["rms:a_p"])
    >>> len(table)
    8
    """
    if isinstance(controllers, StudySpec):
        if roads is not None:
            raise TypeError("give a StudySpec or the study's factors, not both")
        spec = controllers
    else:
        if roads is None:
            raise TypeError("study() needs roads (e.g. {'kind': 'paper_step'})")
        spec = StudySpec(controllers, roads, speeds, {} if params is None else params, seeds,
                         duration, dt, step, metrics, damper, engine)
    return run_study(spec, client=client, chunk_size=chunk_size, output=output,
                     overwrite=overwrite, progress=progress, retries=retries,
                     connect_timeout=connect_timeout, on_chunk=on_chunk)


def _progress_bar(progress, total, initial):
    return progress_bar(progress, total, unit="scenario", desc="study", initial=initial)


def run_study(spec, *, client=None, chunk_size=DEFAULT_CHUNK_SIZE, output=None,
              overwrite=False, progress=None, retries=3, connect_timeout=10.0,
              on_chunk=None):
    """Run the scenarios of a :class:`~mrcontrol.StudySpec` (see :func:`study`).

    Parameters
    ----------
    spec : StudySpec
    client, chunk_size, output, overwrite, progress, retries, connect_timeout, on_chunk
        As :func:`study`.

    Returns
    -------
    pandas.DataFrame
        As :func:`study`.

    Raises
    ------
    ValueError, ConnectionError, RuntimeError
        As :func:`study`.
    TypeError
        If ``spec`` is not a StudySpec, ``output`` is not a path,
        ``client`` is neither a client nor an address, or ``on_chunk`` is
        not callable.
    """
    import pandas as pd

    if not isinstance(spec, StudySpec):
        raise TypeError(f"spec must be a StudySpec, got {type(spec).__name__}")
    chunk_size = integer(chunk_size, "chunk_size", low=1, high=65536)
    retries = integer(retries, "retries", low=0)
    if on_chunk is not None and not callable(on_chunk):
        raise TypeError(f"on_chunk must be a callable or None, got {type(on_chunk).__name__}")
    chunks = study_chunks(spec, chunk_size)
    # the work of the whole study, before anything runs: every scenario's steps
    # times at least the car's states (a loop has more), as simulate_batch counts it
    step = config.defaults["engine.step"] if spec.step is None else spec.step
    total = sum(stop - start for _, start, stop, _ in chunks)
    check_work(math.ceil(spec.duration / step), total, len(STATE_NAMES), caller="study",
               hint="fewer scenarios (seeds, speeds, roads), a shorter duration or a larger step")
    store = None
    if output is not None:
        output = file_path(output, "output")
        if not overwrite:
            _check_layout(output, spec, chunk_size, len(chunks))
        store = StudyOutput(output, spec, chunk_size, len(chunks), overwrite)
    finished = store.done() if store is not None else set()
    todo = [i for i in range(len(chunks)) if i not in finished]
    parts = {}
    bar = _progress_bar(progress, total, total - sum(chunks[i][2] - chunks[i][1]
                                                     for i in todo))

    def record(i, table):
        if store is not None:
            store.write(i, table)
        else:
            parts[i] = table
        bar.update(len(table))
        if on_chunk is not None:
            on_chunk(i, tidy_table(table, spec))

    try:
        if client is None:
            for i in todo:
                record(i, run_chunk(spec, chunks[i]))
        else:
            _run_distributed(spec, chunks, todo, client, record, retries, connect_timeout)
    finally:
        bar.close()
    table = store.read() if store is not None else \
        pd.concat([parts[i] for i in sorted(parts)], ignore_index=True)
    scenarios = np.sort(table["scenario"].to_numpy())
    if len(table) != total or not np.array_equal(scenarios, np.arange(total)):
        where = f"; run it again with overwrite=True to replace {str(output)!r}" \
            if store is not None else ""
        raise RuntimeError(f"the study has {total} scenarios but {len(table)} rows "
                           f"({len(set(scenarios))} distinct scenarios) were collected{where}")
    out = tidy_table(table, spec)
    if store is not None:
        out.attrs.update(chunks=len(chunks), reused_chunks=len(finished))
    return out


def _check_layout(output, spec, chunk_size, n_chunks):
    """Refuse an output of this study whose chunks were cut otherwise (another version)."""
    if not (output / MANIFEST).is_file():
        return
    try:
        have = read_manifest(output)
    except ValueError:
        return              # not a study's output: StudyOutput says so
    same = have.get("digest") == spec.digest() and have.get("chunk_size") == chunk_size
    if same and have.get("chunks") != n_chunks:
        raise ValueError(f"output {str(output)!r} holds this study cut into "
                         f"{have.get('chunks')} chunks, not {n_chunks} (written by another "
                         "version of mrcontrol, or on another engine); its chunks cannot be "
                         "reused: pass overwrite=True (mrcontrol study --overwrite) or "
                         "choose another output")


def _connect(address, timeout):
    from distributed import Client

    timeout = positive(timeout, "connect_timeout")
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as error:
        raise ConnectionError(
            f"no dask scheduler answers at {address!r} within {timeout:g} s ({error}); start "
            "one ('dask scheduler', or dask.distributed.LocalCluster()) and give its address, "
            "e.g. tcp://127.0.0.1:8786, or leave the scheduler out to run in-process") \
            from None


def _run_distributed(spec, chunks, todo, client, record, retries, connect_timeout):
    from distributed import Client, as_completed

    own = isinstance(client, str)
    if own:
        client = _connect(client, connect_timeout)
    elif not isinstance(client, Client):
        raise TypeError("client must be a dask.distributed.Client, a scheduler address or "
                        f"None, got {type(client).__name__}")
    token = f"mrcontrol-study-{spec.digest()[:10]}-{uuid.uuid4().hex[:6]}"
    pending = {}
    costs = chunk_costs(spec, chunks)
    try:
        # The costliest first (dask runs tasks in the order they were submitted): the
        # last tasks to start are the cheap ones, and the workers finish together.
        for i in sorted(todo, key=lambda i: -costs[i]):
            future = client.submit(run_chunk, spec, chunks[i], key=f"{token}-{i}",
                                   retries=retries, pure=False)
            pending[future] = i
        for future in as_completed(list(pending)):
            i = pending.pop(future)
            try:
                table = future.result()
            except Exception as error:
                group = study_plan(spec)[chunks[i][0]]
                raise RuntimeError(
                    f"chunk {i} (controller {spec.controllers[group.controller].label!r}, "
                    f"road {spec.roads[group.road].label!r}) failed: "
                    f"{type(error).__name__}: {error}") from error
            future.release()
            record(i, table)
    finally:
        if pending:
            client.cancel(list(pending))
        if own:
            client.close()


def tidy_table(table, spec):
    """A study's rows in scenario order with the study's column types (private helper).

    Parameters
    ----------
    table : pandas.DataFrame
    spec : StudySpec

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    table = table.sort_values("scenario", kind="stable").reset_index(drop=True)
    out = pd.DataFrame({"scenario": table["scenario"].to_numpy(dtype=np.int64)})
    out["controller"] = pd.Categorical(table["controller"].astype(str),
                                       categories=[c.label for c in spec.controllers])
    out["road"] = pd.Categorical(table["road"].astype(str),
                                 categories=[r.label for r in spec.roads])
    for name in factor_columns(spec)[2:-1]:
        out[name] = table[name].to_numpy(dtype=float)
    seed = table["seed"].to_numpy(dtype=np.int64)
    out["seed"] = pd.arrays.IntegerArray(seed, mask=seed < 0)     # -1: no seed acts
    for name in spec.metrics:
        out[name] = table[name].to_numpy(dtype=float)
    out.attrs = {"factors": factor_columns(spec), "metrics": list(spec.metrics)}
    return out


def read_study(output):
    """Read the table of a study's output directory (finished chunks only).

    Parameters
    ----------
    output : str or os.PathLike
        The ``output`` of :func:`study`.

    Returns
    -------
    pandas.DataFrame
        As :func:`study`; fewer rows if the study was interrupted.

    Raises
    ------
    ValueError
        If ``output`` is not a study's output or holds no finished chunk.
    TypeError
        If ``output`` is not a path.
    """
    output = file_path(output, "output")
    manifest = read_manifest(output)
    return tidy_table(read_parts(output), StudySpec.from_dict(manifest["spec"]))


def add_study_parser(subparsers):
    """Add ``mrcontrol study SPEC.toml`` to a CLI's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``study`` parser (its ``func`` is :func:`study_command`).
    """
    parser = subparsers.add_parser("study", help="run a study described by a TOML file")
    parser.add_argument("spec", metavar="SPEC.toml", help="the study (see docs/studies.rst)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="dask scheduler address, e.g. tcp://host:8786 (default: "
                             "in-process)")
    parser.add_argument("--output", metavar="results.parquet",
                        help="write finished chunks here; rerun to resume")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace what --output holds instead of resuming")
    parser.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE,
                        help=f"scenarios per chunk (default {DEFAULT_CHUNK_SIZE})")
    parser.set_defaults(func=study_command)
    return parser


def study_command(args):
    """Run ``mrcontrol study``: the study of a TOML file, then its summary table.

    Parameters
    ----------
    args : argparse.Namespace
        ``spec`` (path), ``scheduler``, ``output``, and optionally
        ``overwrite`` and ``chunk_size``.

    Returns
    -------
    int
        0, or 2 after a one-line error on stderr (130 if interrupted).
    """
    from .results import study_improvement, study_summary

    output = getattr(args, "output", None)
    try:
        spec = StudySpec.from_toml(args.spec)
        table = run_study(spec, client=getattr(args, "scheduler", None) or None,
                          chunk_size=getattr(args, "chunk_size", None) or DEFAULT_CHUNK_SIZE,
                          output=output, overwrite=getattr(args, "overwrite", False))
    except (ValueError, TypeError, OSError, RuntimeError) as error:
        print(f"mrcontrol study: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        hint = f"; run the same command again to resume from {output}" if output else ""
        print(f"mrcontrol study: interrupted{hint}", file=sys.stderr)
        return 130
    print(f"{len(table)} scenarios, {len(spec.controllers)} controller(s) x "
          f"{len(spec.roads)} road(s)" + (f"; results in {output}" if output else ""))
    if table.attrs.get("reused_chunks"):
        print(f"resumed: {table.attrs['reused_chunks']} of {table.attrs['chunks']} chunks "
              f"reused from {output}")
    print(study_summary(table, percentiles=(95,)).to_string(float_format="{:.4g}".format))
    if "passive" in table["controller"].cat.categories and len(spec.controllers) > 1:
        print("\nchange against passive (%, mean over paired scenarios):")
        print(study_improvement(table).to_string(float_format="{:+.2f}".format))
    return 0

"""The output of a study on disk: one Parquet file per finished chunk, and a manifest.

``output="results.parquet"`` is a directory::

    results.parquet/_study.json          format, spec digest, chunk size, the spec
    results.parquet/part-000000.parquet  the rows of chunk 0
    ...

Parts are written under a temporary name and renamed, so a part on disk is
always complete; a rerun of the same study skips the chunks whose parts
exist. ``pandas.read_parquet("results.parquet")`` reads the whole table
(the manifest's leading ``_`` hides it from Parquet readers), and
:func:`mrcontrol.read_study` reads it back with the study's column types.
Both readers here check what they read -- the manifest's JSON, its keys and
spec, each part's columns and values -- and refuse a damaged or foreign file
with a ``ValueError`` that names it.
"""

from __future__ import annotations

import json
import numbers
import os
import re
from pathlib import Path

import numpy as np

from .plan import factor_columns, study_plan
from .spec import StudySpec
from .toml_files import read_text

__all__ = ["StudyOutput", "MANIFEST", "FORMAT"]

#: Name of the manifest inside an output directory.
MANIFEST = "_study.json"

#: Format tag of the manifest.
FORMAT = "mrcontrol-study/1"

_PART = re.compile(r"part-(\d{6})\.parquet\Z")
_OURS = re.compile(r"(part-\d{6}\.parquet|\.part-\d{6}\.parquet\.tmp|_study\.json(\.tmp)?)\Z")


class StudyOutput:
    """The output directory of one study (created, resumed, or refused).

    Parameters
    ----------
    path : str or os.PathLike
        The directory (``results.parquet``).
    spec : StudySpec
        The study.
    chunk_size : int
        Scenarios per chunk (part of the study's identity: it numbers the
        chunks).
    n_chunks : int
        Number of chunks.
    overwrite : bool, optional
        Start afresh: delete the parts and manifest already there (of this
        study or another).

    Raises
    ------
    ValueError
        If ``path`` holds another study and ``overwrite`` is false (the
        message says how to resume or overwrite), or if it is a file or
        holds files that are not a study's (never deleted).
    """

    def __init__(self, path, spec, chunk_size, n_chunks, overwrite=False):
        self.path = path = Path(path)
        self.manifest = {"format": FORMAT, "digest": spec.digest(), "chunk_size": chunk_size,
                         "chunks": n_chunks, "spec": spec.to_dict()}
        how = ("to resume it, run that study again with the same spec and chunk_size; to "
               "replace it, pass overwrite=True (mrcontrol study --overwrite) or choose "
               "another output")
        if path.exists() and not path.is_dir():     # never deleted, even with overwrite
            raise ValueError(f"output {str(path)!r} is a file, not a study's directory; "
                             "choose another output")
        if path.is_dir() and any(path.iterdir()):
            have = self._read_manifest()
            if overwrite:
                self._clear()
            elif have is None:
                raise ValueError(f"output {str(path)!r} exists and is not a study's output; "
                                 "choose another output or pass overwrite=True")
            elif any(have.get(k) != self.manifest[k] for k in ("format", "digest",
                                                                "chunk_size")):
                raise ValueError(f"output {str(path)!r} holds another study (its spec or "
                                 f"chunk_size differs from this one's); {how}")
        path.mkdir(parents=True, exist_ok=True)
        self._write_manifest()

    def _read_manifest(self):
        try:
            manifest = json.loads((self.path / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return manifest if isinstance(manifest, dict) else None

    def _write_manifest(self):
        temporary = self.path / (MANIFEST + ".tmp")
        temporary.write_text(json.dumps(self.manifest, indent=1), encoding="utf-8")
        os.replace(temporary, self.path / MANIFEST)

    def _clear(self):
        foreign = [p.name for p in self.path.iterdir() if not _OURS.match(p.name)]
        if foreign:
            raise ValueError(f"output {str(self.path)!r} holds files that are not a study's "
                             f"({', '.join(sorted(foreign)[:5])}); not overwriting it; "
                             "choose another output")
        for p in self.path.iterdir():
            p.unlink()

    def done(self):
        """Numbers of the chunks whose parts are on disk.

        Returns
        -------
        set of int
        """
        out = set()
        for p in self.path.iterdir():
            match = _PART.match(p.name)
            if match and int(match.group(1)) < self.manifest["chunks"]:
                out.add(int(match.group(1)))
        return out

    def write(self, chunk, table):
        """Write the rows of a finished chunk (atomically).

        Parameters
        ----------
        chunk : int
            Chunk number.
        table : pandas.DataFrame
        """
        temporary = self.path / f".part-{chunk:06d}.parquet.tmp"
        table.to_parquet(temporary, index=False)
        os.replace(temporary, self.path / f"part-{chunk:06d}.parquet")

    def read(self):
        """The rows of every part on disk, in chunk order.

        Returns
        -------
        pandas.DataFrame
        """
        return read_parts(self.path)


def _part_error(part, text):
    return ValueError(f"study part {str(part)!r} {text}; it is damaged or not a part of this "
                      "study: delete it (the study reruns its chunk) or read another output")


def _check_part(part, table, spec, columns, scenarios):
    """``table`` if it holds rows of ``spec``'s study; else a ``ValueError`` naming ``part``."""
    import pandas as pd

    missing = [c for c in columns if c not in table.columns]
    extra = [str(c) for c in table.columns if c not in columns]
    if missing or extra:
        raise _part_error(part, f"has the columns of another table (missing: "
                                f"{', '.join(missing) or 'none'}; unexpected: "
                                f"{', '.join(extra[:5]) or 'none'})")
    for name in columns:
        values = table[name]
        if name == "speed" and not (values.isin(spec.speeds) | values.isna()).all():
            bad = values[~(values.isin(spec.speeds) | values.isna())].iloc[0]
            raise _part_error(part, f"has speed {bad!r}, not one of the study's "
                                    f"({', '.join(map(str, spec.speeds))} m/s)")
        if name in ("controller", "road"):
            labels = [c.label for c in (spec.controllers if name == "controller"
                                        else spec.roads)]
            bad = ~values.isin(labels)
            if bad.any():
                raise _part_error(part, f"has {name} {values[bad].iloc[0]!r}, not one of the "
                                        f"study's ({', '.join(labels)})")
            continue
        if not pd.api.types.is_numeric_dtype(values) or pd.api.types.is_bool_dtype(values):
            raise _part_error(part, f"has non-numeric values in column {name!r} "
                                    f"({values.dtype})")
        numbers_ = values.to_numpy(dtype=float, na_value=np.nan)
        if np.isinf(numbers_).any():
            raise _part_error(part, f"has infinite values in column {name!r}")
        if name in ("scenario", "seed"):
            low = 0 if name == "scenario" else -1
            if np.isnan(numbers_).any() or (numbers_ != np.round(numbers_)).any() or \
                    (numbers_ < low).any():
                raise _part_error(part, f"has values in column {name!r} that are not "
                                        f"integers >= {low}")
    if (table["scenario"] >= scenarios).any():
        raise _part_error(part, f"numbers scenarios up to {int(table['scenario'].max())}; the "
                                f"study has {scenarios}")
    return table


def read_parts(path):
    """Concatenate the parts of an output directory, each checked against its manifest.

    Parameters
    ----------
    path : str or os.PathLike
        A study's output directory.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    ValueError
        If ``path`` is not a study's output (see :func:`read_manifest`),
        holds no finished chunk, or a part is not a Parquet file of this
        study's rows (wrong columns, non-numeric or infinite values, labels
        or scenario numbers that are not the study's, a scenario twice).
    OSError
        If a part cannot be read.
    """
    import pandas as pd

    manifest = read_manifest(path)
    spec = StudySpec.from_dict(manifest["spec"])
    columns = ["scenario", *factor_columns(spec), *spec.metrics]
    scenarios = sum(group.size for group in study_plan(spec))
    parts = sorted(p for p in Path(path).iterdir()
                   if _PART.match(p.name) and int(_PART.match(p.name).group(1))
                   < manifest["chunks"])
    if not parts:
        raise ValueError(f"output {str(path)!r} holds no finished chunk")
    tables = []
    for part in parts:
        with open(part, "rb"):      # an unreadable file is an OSError, as any
            pass
        try:
            table = pd.read_parquet(part)
        except (ValueError, TypeError, OSError) as error:
            raise _part_error(part, f"is not a readable Parquet file ({error})") from None
        tables.append(_check_part(part, table, spec, columns, scenarios))
    table = pd.concat(tables, ignore_index=True)
    twice = table["scenario"].duplicated()
    if twice.any():
        raise ValueError(f"output {str(path)!r}: scenario {int(table['scenario'][twice].iloc[0])}"
                         " appears in two parts; delete the damaged parts (their chunks rerun)")
    return table


def _integer(value, low):
    return isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= low


def read_manifest(path):
    """The manifest of an output directory, checked.

    Parameters
    ----------
    path : str or os.PathLike
        A study's output directory.

    Returns
    -------
    dict
        ``format``, ``digest``, ``chunk_size``, ``chunks`` and ``spec`` (a
        dict that :meth:`StudySpec.from_dict` accepts).

    Raises
    ------
    ValueError
        If ``path`` is not a study's output (no manifest), or its manifest
        is not UTF-8 JSON, not an object, of another format, or lacks a key
        or has one of the wrong type, or its spec is not a valid study (the
        message names the file and what is wrong).
    OSError
        If the manifest exists but cannot be read.
    """
    file = Path(path) / MANIFEST
    if not file.is_file():
        raise ValueError(f"{str(path)!r} is not the output of a study (no {MANIFEST} of "
                         f"format {FORMAT!r})")
    where = f"study manifest {str(file)!r}"
    try:
        manifest = json.loads(read_text(file, "study manifest"))
    except (json.JSONDecodeError, RecursionError) as error:
        error = error if isinstance(error, ValueError) else "nested too deeply"
        raise ValueError(f"{where} is not valid JSON ({error}); it is damaged: run the study "
                         "again with overwrite=True") from None
    if not isinstance(manifest, dict):
        raise ValueError(f"{where} holds a JSON {type(manifest).__name__}, not an object "
                         "with the keys format, digest, chunk_size, chunks and spec")
    if manifest.get("format") != FORMAT:
        raise ValueError(f"{where} is not of format {FORMAT!r} (format "
                         f"{manifest.get('format')!r})")
    for key, ok, accepted in [("digest", lambda v: isinstance(v, str), "a string"),
                              ("chunk_size", lambda v: _integer(v, 1), "an integer >= 1"),
                              ("chunks", lambda v: _integer(v, 0), "an integer >= 0"),
                              ("spec", lambda v: isinstance(v, dict), "an object")]:
        if key not in manifest:
            raise ValueError(f"{where} has no {key!r}")
        if not ok(manifest[key]):
            raise ValueError(f"{where}: {key!r} must be {accepted}, got {manifest[key]!r:.60}")
    try:
        StudySpec.from_dict(manifest["spec"])
    except (TypeError, ValueError) as error:
        raise ValueError(f"{where}: its spec is not a valid study: {error}") from None
    return manifest

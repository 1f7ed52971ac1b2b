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
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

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
            return json.loads((self.path / MANIFEST).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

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


def read_parts(path):
    """Concatenate the parts of an output directory (private helper).

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    parts = sorted(p for p in Path(path).iterdir() if _PART.match(p.name))
    if not parts:
        raise ValueError(f"output {str(path)!r} holds no finished chunk")
    return pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True)


def read_manifest(path):
    """The manifest of an output directory.

    Raises
    ------
    ValueError
        If ``path`` is not a study's output.
    """
    try:
        manifest = json.loads((Path(path) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        manifest = None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not the output of a study (no {MANIFEST} of "
                         f"format {FORMAT!r})")
    return manifest

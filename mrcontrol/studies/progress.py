"""Progress bars for long runs (private): tqdm where installed, quiet when not interactive."""

from __future__ import annotations

import sys

__all__ = ["progress_bar", "finish"]


class _Quiet:
    def update(self, n=1):
        pass

    def close(self):
        pass


def progress_bar(progress, total, *, unit, desc, initial=0):
    """A tqdm bar (``progress=None``: only on an interactive terminal), or a silent one.

    tqdm is an extra (``pip install mrcontrol[study]``); without it the bar
    is silent.
    """
    try:
        from tqdm import tqdm
    except ImportError:
        return _Quiet()
    disable = None if progress is None else not progress
    return tqdm(total=total, initial=initial, unit=unit, desc=desc, disable=disable,
                file=sys.stderr)


def finish(bar):
    """Fill ``bar`` to its total and close it: a run that stops early (converged) is done."""
    remaining = getattr(bar, "total", None), getattr(bar, "n", None)
    if None not in remaining and remaining[0] > remaining[1]:
        bar.update(remaining[0] - remaining[1])
    bar.close()

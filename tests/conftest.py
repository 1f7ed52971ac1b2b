"""Test configuration: a non-interactive backend, and one JAX compilation cache.

The suite compiles the same loops in several processes (pytest-xdist workers,
the notebooks' kernels); JAX's persistent compilation cache, in a directory
of the system's temporary folder that those processes share (set through the
environment, so the kernels inherit it), compiles each once. It holds
compiled code only, keyed by the program and the JAX version, so it never
changes a result.
"""

import os
import tempfile
from pathlib import Path

_USER = getattr(os, "getuid", lambda: 0)()
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR",
                      str(Path(tempfile.gettempdir()) / f"mrcontrol-tests-jax-{_USER}"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.2")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")

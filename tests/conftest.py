"""Test configuration: a non-interactive backend, one JAX compilation cache, JAX skips.

The suite compiles the same loops in several processes (pytest-xdist workers,
the notebooks' kernels); JAX's persistent compilation cache, in a directory
of the system's temporary folder that those processes share (set through the
environment, so the kernels inherit it), compiles each once. It holds
compiled code only, keyed by the program and the JAX version, so it never
changes a result.

A test that needs JAX carries ``@pytest.mark.jax`` (or takes the ``jax``
fixture): it is skipped where JAX is not installed, and every other test,
the numpy engine's included, still runs.
"""

import importlib.util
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


def pytest_configure(config):
    config.addinivalue_line("markers", "jax: needs JAX; skipped where JAX is not installed")


def _has_jax():
    return importlib.util.find_spec("jax") is not None


def pytest_runtest_setup(item):
    if item.get_closest_marker("jax") is not None and not _has_jax():
        pytest.skip("needs JAX (pip install 'mrcontrol[engine]')")


@pytest.fixture
def jax():
    """The ``jax`` module; the test is skipped where JAX is not installed."""
    return pytest.importorskip("jax")


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")

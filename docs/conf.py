"""Sphinx configuration for mrcontrol."""

import os
import sys
from pathlib import Path

import mrcontrol

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "mrcontrol"
author = "mrcontrol developers"
copyright = "2026, mrcontrol developers"
release = mrcontrol.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "mrcontrol_output",
    "mrcontrol_api",
    "myst_nb",
]
autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
intersphinx_mapping = {}
# _generated/ holds the benchmark tables the pages include (benchmarks/*.py --write).
exclude_patterns = ["_build", "_generated", "**.ipynb_checkpoints"]

# The notebooks (docs/notebooks links to ../notebooks) are executed by the build
# and shown with their outputs; a cell that raises fails the build. "cache" reruns
# a notebook only when its code changed (jupyter-cache in _build/.jupyter_cache):
# a fresh checkout, as in CI, runs them all; after changing the library, delete
# that folder to rerun them locally.
nb_execution_mode = "cache"
nb_execution_cache_path = str(Path(__file__).parent / "_build" / ".jupyter_cache")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
# Kernels draw figures inline: a non-interactive backend chosen for the test run
# (MPLBACKEND=Agg) would leave the notebooks without figures.
if os.environ.get("MPLBACKEND", "").lower() == "agg":
    del os.environ["MPLBACKEND"]
html_theme = "alabaster"
html_static_path = ["_static"]
templates_path = ["_templates"]
nitpicky = False

"""Collection rules for the whole repository (the tests' fixtures are in tests/conftest.py)."""

# The deprecated alias modules warn when imported, and hold no doctests.
collect_ignore = ["mrcontrol/designs.py", "mrcontrol/fuzzy/paper.py"]

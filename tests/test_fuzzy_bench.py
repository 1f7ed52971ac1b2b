"""Smoke test of the benchmark's helpers (the benchmark itself is not run here)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ferrifuzz")
pytest.importorskip("skfuzzy")

PATH = Path(__file__).parent.parent / "benchmarks" / "bench_fuzzy.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_fuzzy", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# scikit-fuzzy 0.5.0 calls np.maximum with 3 positional arguments (deprecated in numpy 2)
@pytest.mark.filterwarnings("ignore::DeprecationWarning:skfuzzy")
def test_benchmark_helpers_on_a_few_points():
    bench = _bench()
    from mrcontrol.paper import paper_fuzzy_system

    fis = paper_fuzzy_system()
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-1, 1, (2, 3))
    rows = bench._run_n(fis, bench.build_ferrifuzz(fis), bench.build_skfuzzy(fis), a, b,
                        repeats=1, sk_point_subset=2, sk_array_subset=3)
    errs = {(r["library"].split()[0], r["mode"]): r["err"] for r in rows}
    assert errs[("mrcontrol", "evaluate(arrays)")] <= 1e-12
    assert errs[("mrcontrol", "scalar_function()")] <= 1e-12
    # the anchors sample the output: errors of 1e-6 .. 1e-2 (resolution 200 / 201 points)
    assert 1e-7 < errs[("ferrifuzz", "compute_batch")] < 2e-2
    assert 1e-7 < errs[("scikit-fuzzy", "arrays")] < 2e-3
    assert "mrcontrol x faster" in bench.format_table(rows)

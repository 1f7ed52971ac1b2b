"""Benchmark: mrcontrol's fuzzy engine against ferrifuzz 0.2.1 and scikit-fuzzy 0.5.0.

All three evaluate the paper's controller (Table 2 rules, min/max, centroid)
with identical membership functions (evenly spaced triangles on [-1, 1]) on
the same uniformly random inputs, for N = 1, 1,000 and 100,000 points.  Each
timing is the best of several repeats.  The error column is the maximum
absolute deviation from the exact reference, mrcontrol's general exact path
(candidate kink points, a different code path from the fast one that is
timed; the test suite checks it against a refined fine grid to 1e-12).

Slow modes are timed on a subset of the points and reported per point (the
"timed" column says how many points were run).

Run::

    python benchmarks/bench_fuzzy.py            # full run, about a minute
    python benchmarks/bench_fuzzy.py --quick    # smaller N, a few seconds

The anchors come with the ``bench`` extra: ``pip install -e .[bench]``.
"""

import argparse
import platform
import time
import warnings

import numpy as np

from mrcontrol.paper import paper_fuzzy_system

__all__ = ["build_ferrifuzz", "build_skfuzzy", "exact_reference", "run", "main"]


def build_ferrifuzz(fis, resolution=200):
    """ferrifuzz.FuzzySystem with the same terms and rules as `fis`."""
    import ferrifuzz as ff

    system = ff.FuzzySystem(and_method="min", or_method="max", defuzz_method="centroid",
                            resolution=resolution)
    for var in fis.inputs + fis.outputs:
        v = ff.Variable(var.name, *var.universe)
        for label, mf in var.terms.items():
            v[label] = ff.TriangularMF(*mf.params)
        (system.add_output if var in fis.outputs else system.add_input)(v)
    for rule in fis.rules:
        ante = " AND ".join(f"{k} IS {v}" for k, v in rule.antecedent.items())
        (out, label), = rule.consequent.items()
        system += f"IF {ante} THEN {out} IS {label}"
    return system


def build_skfuzzy(fis, n_in=201, n_out=201):
    """skfuzzy ControlSystem with the same terms and rules (universes of n points)."""
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    ants = []
    for var in fis.inputs:
        a = ctrl.Antecedent(np.linspace(*var.universe, n_in), var.name)
        for label, mf in var.terms.items():
            a[label] = fuzz.trimf(a.universe, list(mf.params))
        ants.append(a)
    out = fis.outputs[0]
    c = ctrl.Consequent(np.linspace(*out.universe, n_out), out.name)
    for label, mf in out.terms.items():
        c[label] = fuzz.trimf(c.universe, list(mf.params))
    rules = [ctrl.Rule(ants[0][r.antecedent[fis.input_names[0]]]
                       & ants[1][r.antecedent[fis.input_names[1]]],
                       c[r.consequent[out.name]]) for r in fis.rules]
    return ctrl.ControlSystem(rules)


def exact_reference(fis, a, b):
    """Exact centroid from the general candidate-point path (fast paths off)."""
    saved, fis._fast = fis._fast, (None, None)
    try:
        return np.concatenate([fis.evaluate(a[j:j + 5000], b[j:j + 5000])
                               for j in range(0, a.size, 5000)])
    finally:
        fis._fast = saved


def _best(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _per_point_loop(call, a, b, loops):
    """Time a per-point call over len(a) points, `loops` passes; returns (s/point, outputs)."""
    def run():
        for _ in range(loops):
            out = [call(x, y) for x, y in zip(a, b)]
        return out
    return run


def run(ns=(1, 1000, 100_000), repeats=5, seed=0, sk_point_subset=200, sk_array_subset=5000):
    """Time every library and mode; return a list of result rows (dicts)."""
    fis = paper_fuzzy_system()
    ff = build_ferrifuzz(fis)
    sk_sys = build_skfuzzy(fis)
    rng = np.random.default_rng(seed)
    rows = []
    for n in ns:
        a, b = rng.uniform(-1, 1, (2, n))
        rows += _run_n(fis, ff, sk_sys, a, b, repeats, sk_point_subset, sk_array_subset)
    return rows


def _run_n(fis, ff, sk_sys, a, b, repeats, sk_point_subset, sk_array_subset):
    """Result rows for one N (see :func:`run`)."""
    import ferrifuzz
    from skfuzzy import control as ctrl

    n = a.size
    rows = []
    scalar = fis.scalar_function()
    al, bl = a.tolist(), b.tolist()
    ref = exact_reference(fis, a, b)

    def add(lib, mode, n_timed, seconds, out, ref_part):
        rows.append({"library": lib, "mode": mode, "N": n, "timed": n_timed,
                     "us": 1e6 * seconds / n_timed,
                     "err": float(np.max(np.abs(np.asarray(out, float) - ref_part)))})

    loops = max(1, 20000 // n)      # enough calls for a stable per-point time
    if n == 1:
        t, out = _best(_per_point_loop(fis.evaluate, al, bl, loops), repeats)
        add("mrcontrol", "evaluate(x, y)", n * loops, t, out, ref)
    else:
        t, out = _best(lambda: fis.evaluate(a, b), repeats)
        add("mrcontrol", "evaluate(arrays)", n, t, out, ref)
        m = min(n, 20000)
        t, out = _best(_per_point_loop(fis.evaluate, al[:m], bl[:m], 1), repeats)
        add("mrcontrol", "evaluate(x, y) loop", m, t, out, ref[:m])
    t, out = _best(_per_point_loop(scalar, al[:20000], bl[:20000], loops if n == 1 else 1),
                   repeats)
    add("mrcontrol", "scalar_function()", min(n, 20000) * (loops if n == 1 else 1), t,
        out, ref[:20000])
    cols = {fis.input_names[0]: a, fis.input_names[1]: b}
    t, out = _best(lambda: ff.compute_batch(cols)[fis.output_names[0]], repeats)
    add("ferrifuzz " + ferrifuzz.__version__, "compute_batch", n, t, out, ref)
    m = min(n, 20000)
    t, out = _best(_per_point_loop(lambda x, y: ff.evaluate([x, y])[0], al[:m], bl[:m],
                                   loops if n == 1 else 1), repeats)
    add("ferrifuzz " + ferrifuzz.__version__, "evaluate (per point)",
        m * (loops if n == 1 else 1), t, out, ref[:m])
    sim = ctrl.ControlSystemSimulation(sk_sys, cache=False)

    def sk_point(x, y):
        sim.input[fis.input_names[0]] = x
        sim.input[fis.input_names[1]] = y
        sim.compute()
        return sim.output[fis.output_names[0]]

    m = min(n, sk_point_subset)
    t, out = _best(_per_point_loop(sk_point, al[:m], bl[:m], 1), max(1, repeats // 2))
    add("scikit-fuzzy 0.5.0", "per point", m, t, out, ref[:m])
    m = min(n, sk_array_subset)
    sim_arr = ctrl.ControlSystemSimulation(sk_sys, cache=False)

    def sk_arrays():
        sim_arr.input[fis.input_names[0]] = a[:m]
        sim_arr.input[fis.input_names[1]] = b[:m]
        sim_arr.compute()
        return np.atleast_1d(sim_arr.output[fis.output_names[0]])

    t, out = _best(sk_arrays, max(1, repeats // 2))
    add("scikit-fuzzy 0.5.0", "arrays", m, t, out, ref[:m])
    return rows


def edge_check(fis=None):
    """Outputs at the universe corner (1, 1) and beyond it, for each library."""
    from skfuzzy import control as ctrl

    fis = fis or paper_fuzzy_system()
    ff = build_ferrifuzz(fis)
    sim = ctrl.ControlSystemSimulation(build_skfuzzy(fis), cache=False)
    out = {}
    for v in (1.0, 1.5):
        sim.input[fis.input_names[0]] = v
        sim.input[fis.input_names[1]] = v
        sim.compute()
        out[v] = (fis.evaluate(v, v), ff.evaluate([v, v])[0], sim.output[fis.output_names[0]])
    return out


def format_table(rows):
    """Text table with the speed-up of mrcontrol over each row at the same N."""
    best = {}
    for r in rows:
        if r["library"] == "mrcontrol" and r["mode"] != "scalar_function()":
            best.setdefault(r["N"], r["us"])
    lines = [f"{'library':<19} {'mode':<22} {'N':>7} {'timed':>7} {'us/point':>10} "
             f"{'mrcontrol x faster':>18} {'max abs err':>12}"]
    for r in rows:
        ratio = r["us"] / best[r["N"]]
        lines.append(f"{r['library']:<19} {r['mode']:<22} {r['N']:>7} {r['timed']:>7} "
                     f"{r['us']:>10.3f} {ratio:>18.1f} {r['err']:>12.1e}")
    return "\n".join(lines)


def main(argv=None):
    """Command-line entry point."""
    from doc_tables import add_write_option, command, write  # benchmarks/ is on sys.path

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 1, 100, 2000")
    parser.add_argument("--repeats", type=int, default=5)
    add_write_option(parser, "bench_fuzzy.txt")
    args = parser.parse_args(argv)
    ns = (1, 100, 2000) if args.quick else (1, 1000, 100_000)
    warnings.filterwarnings("ignore", category=DeprecationWarning)   # skfuzzy, numpy 2
    t0 = time.perf_counter()
    rows = run(ns=ns, repeats=args.repeats)
    print(f"Python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.machine()}; best of {args.repeats} repeats")
    print("'mrcontrol x faster' = this row's us/point / mrcontrol's evaluate at the same N")
    print("scikit-fuzzy per point and on arrays are timed on subsets ('timed' column)")
    lines = [format_table(rows)]
    for v, (ours, ffv, skv) in edge_check().items():
        lines.append(f"edge Vs = Vrel = {v}: mrcontrol {ours:.6f}, ferrifuzz {ffv:.6f}, "
                     f"scikit-fuzzy {skv:.6f}")
    print("\n".join(lines))
    if args.write:
        write("bench_fuzzy.txt", "\n".join([f"best of {args.repeats} repeats", *lines]),
              command("bench_fuzzy.py", argv))
    print(f"total {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()

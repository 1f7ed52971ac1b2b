"""Identification of Spencer's Bouc-Wen damper from virtual test-rig data, in one run.

Test-rig data of ``SPENCER_1997`` (3 amplitudes x 3 frequencies x 3 currents, 3 cycles
each after a ramp-in cycle, 1 kHz, force noise 1 % of each test's RMS) are fitted with
``fit_damper(SpencerBoucWen, ...)`` from a start 30 % off every parameter, once with the
exact Jacobian from JAX and once with scipy's finite-difference Jacobian of the same
compiled simulation. Prints the time of each, their ratio, the recovered parameters
against the true ones with their confidence intervals, and the poorly identified
parameter combinations.

    python benchmarks/bench_identify.py
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from mrcontrol.damper import SPENCER_1997, SpencerBoucWen, fit_damper, test_rig


def main():
    t0 = time.perf_counter()
    data = test_rig(SpencerBoucWen(), amplitudes=[0.005, 0.010, 0.015],
                    frequencies=[1.0, 2.0, 4.0], currents=[0.0, 1.0, 2.0], cycles=3,
                    sample_rate=1000.0, noise=0.01, seed=1)
    print(f"rig: {data['test'].nunique()} tests, {len(data)} samples, "
          f"{time.perf_counter() - t0:.1f} s")
    rng = np.random.default_rng(2)
    free = [f.name for f in dataclasses.fields(SPENCER_1997)
            if f.name not in ("A", "n", "u_max")]
    off = {n: getattr(SPENCER_1997, n) * (1.0 + 0.3 * rng.choice([-1.0, 1.0])) for n in free}
    start = SpencerBoucWen(dataclasses.replace(SPENCER_1997, **off))
    results = {}
    for jacobian in ("jax", "2-point"):
        r = fit_damper(start, data, starts=1, jacobian=jacobian)
        results[jacobian] = r
        print(f"{jacobian:8s} {r.seconds:7.1f} s  cost {r.cost:.6g}  nfev {r.starts['nfev'][0]}"
              f"  njev {r.starts['njev'][0]}  worst NRMSE {r.errors['nrmse'].max():.3%}")
    print(f"ratio finite differences / JAX: "
          f"{results['2-point'].seconds / results['jax'].seconds:.1f}x")
    r = results["jax"]
    table = r.parameters[r.parameters["fitted"]].copy()
    table["true"] = [getattr(SPENCER_1997, n) for n in table.index]
    table["error %"] = 100.0 * (table["value"] / table["true"] - 1.0)
    table["ci covers"] = (table["ci_low"] <= table["true"]) & (table["true"] <= table["ci_high"])
    print(table[["true", "start", "value", "error %", "relative_std", "ci covers"]]
          .to_string(float_format=lambda v: f"{v:.5g}"))
    within = (table["error %"].abs() <= 2.0)
    print(f"within 2 %: {int(within.sum())} of {len(table)}; outside: "
          f"{list(table.index[~within])}")
    print("poorly identified combinations (relative std > 1 %):")
    print(r.poorly_identified(0.01).to_string())


if __name__ == "__main__":
    main()

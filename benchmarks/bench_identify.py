"""Identification of Spencer's Bouc-Wen damper from virtual test-rig data, in one run.

Test-rig data of ``SPENCER_1997`` (3 amplitudes x 3 frequencies x 3 currents, 3 cycles
each after a ramp-in cycle, 1 kHz, force noise 1 % of each test's RMS) are fitted with
``fit_damper(SpencerBoucWen, ...)`` from a start 30 % off every parameter:

1. with the exact Jacobian from JAX (``jacobian="jax"``, the default);
2. baseline (a): ``scipy.optimize.least_squares`` with finite-difference Jacobians of
   the same compiled JAX replay (``jacobian="2-point"``), a full fit;
3. baseline (b): ``scipy.optimize.least_squares`` with finite-difference Jacobians of a
   plain scipy simulation (``solve_ivp`` LSODA per test, rtol 1e-6, the way one would
   write it without mrcontrol). A full fit would take hours: the cost of one residual
   evaluation is measured and multiplied by the evaluations a fit needs (those of the
   JAX fit, each Jacobian 12 evaluations), as the printout says.

Prints the time of each and the ratios, the recovered parameters against the true
ones with their confidence intervals, and the poorly identified combinations.

    python benchmarks/bench_identify.py
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from mrcontrol.damper import SPENCER_1997, SpencerBoucWen, fit_damper, test_rig


def scipy_residual(values, data):
    """Normalised force residuals of all tests by ``solve_ivp`` (LSODA), test by test."""
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicHermiteSpline

    model = SpencerBoucWen(dataclasses.replace(SPENCER_1997, **values))
    out = []
    for _, g in data.groupby("test", sort=False):
        t, x, v = (g[k].to_numpy() for k in ("time", "displacement", "velocity"))
        x = x - x[0]
        motion = CubicHermiteSpline(t, x, v)
        speed = motion.derivative()
        current = float(g["current"].iloc[0])

        def rhs(tt, s, motion=motion, speed=speed, current=current):
            state = np.array([float(motion(tt)), *s])
            return model.derivatives(state, float(speed(tt)), current)[1:]

        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(3), method="LSODA", t_eval=t,
                        rtol=1e-6, atol=1e-10)
        force = model.force(np.vstack([x, sol.y]), v)
        measured = g["force"].to_numpy()
        out.append((force - measured) / np.sqrt(np.mean(measured ** 2)))
    return np.concatenate(out)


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
    jax_fit = results["jax"]
    print(f"ratio (a), finite differences of the same compiled replay / JAX: "
          f"{results['2-point'].seconds / jax_fit.seconds:.1f}x (both measured)")
    t0 = time.perf_counter()
    scipy_residual(off, data)
    per_eval = time.perf_counter() - t0
    evaluations = int(jax_fit.starts["nfev"][0]) + len(free) * int(jax_fit.starts["njev"][0])
    estimate = evaluations * per_eval
    print(f"baseline (b), solve_ivp per test: one residual evaluation {per_eval:.1f} s "
          f"(measured); a fit with the JAX fit's nfev + {len(free)} x njev = {evaluations} "
          f"evaluations: {estimate:.0f} s (extrapolated)")
    print(f"ratio (b), finite differences of a plain scipy simulation / JAX: "
          f"{estimate / jax_fit.seconds:.0f}x (extrapolated)")
    table = jax_fit.parameters[jax_fit.parameters["fitted"]].copy()
    table["true"] = [getattr(SPENCER_1997, n) for n in table.index]
    table["error %"] = 100.0 * (table["value"] / table["true"] - 1.0)
    table["ci covers"] = (table["ci_low"] <= table["true"]) & (table["true"] <= table["ci_high"])
    print(table[["true", "start", "value", "error %", "relative_std", "ci covers"]]
          .to_string(float_format=lambda v: f"{v:.5g}"))
    within = (table["error %"].abs() <= 2.0)
    print(f"within 2 %: {int(within.sum())} of {len(table)}; outside: "
          f"{list(table.index[~within])}")
    print("poorly identified combinations (relative std > 1 %):")
    print(jax_fit.poorly_identified(0.01).to_string())


if __name__ == "__main__":
    main()

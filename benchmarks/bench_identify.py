"""Identification of Spencer's Bouc-Wen damper from virtual test-rig data, in one run.

Test-rig data of ``SPENCER_1997`` (3 amplitudes x 3 frequencies x 3 currents, 3 cycles
each after a ramp-in cycle, 1 kHz, force noise 1 % of each test's RMS) are fitted with
``fit_damper(SpencerBoucWen, ...)`` from a start 30 % off every parameter:

1. with the exact Jacobian from JAX (``jacobian="jax"``, the default);
2. baseline (a): ``scipy.optimize.least_squares`` with finite-difference Jacobians of
   the same compiled JAX replay (``jacobian="2-point"``), a full fit;
3. baseline (b): ``scipy.optimize.least_squares`` with finite-difference Jacobians of a
   plain scipy simulation (``solve_ivp`` LSODA per test, rtol 1e-6, the way one would
   write it without mrcontrol), fitting the JAX fit's parameters from the same start,
   with the same residuals, bounds, method and tolerances (the difference step 1e-3,
   the square root of the integration's relative error: smaller steps difference the
   solver's error). Its evaluations take about 8 s each, so it is stopped when it
   has run 10 times as long as the JAX fit (``--cap``): if it has not returned by
   then, the JAX fit is at least that many times faster, measured. ``--full`` lets
   it run to its end (up to 100 evaluations and their Jacobians).

Prints the time of each and the ratios, the recovered parameters against the true
ones with their confidence intervals, and the poorly identified combinations.

    python benchmarks/bench_identify.py
    python benchmarks/bench_identify.py --cap 20    # baseline (b) stopped at 20x
    python benchmarks/bench_identify.py --full      # baseline (b) to the end
"""

from __future__ import annotations

import argparse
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


class _OutOfTime(Exception):
    """Raised by the baseline's residual when the baseline has used its time."""


def scipy_fit(start, names, data, seconds):
    """Baseline (b): least squares with finite-difference Jacobians of ``scipy_residual``.

    The parameters ``names`` are fitted from ``start`` (the others held there),
    relative to their start values, with ``fit_damper``'s default bounds (``x0``
    signed, the others >= 0), ``method="trf"``, ``x_scale="jac"``, tolerances
    1e-8 and at most 100 evaluations. Returns ``(status, evaluations, best cost
    among them, its values, seconds)``: status ``"stopped"`` once ``seconds`` have
    passed, else least_squares' own message.
    """
    from scipy.optimize import least_squares

    scale = np.array([start[n] for n in names])
    low = np.array([-np.inf if n == "x0" else 0.0 for n in names])
    best = {"cost": np.inf, "x": np.ones(len(names)), "n": 0}
    t0 = time.perf_counter()

    def residual(x):
        if time.perf_counter() - t0 > seconds:
            raise _OutOfTime
        r = scipy_residual({**start, **dict(zip(names, x * scale))}, data)
        best["n"] += 1
        cost = 0.5 * float(r @ r)
        if cost < best["cost"]:
            best.update(cost=cost, x=x.copy())
        return r

    try:
        status = least_squares(residual, np.ones(len(names)), jac="2-point", diff_step=1e-3,
                               bounds=(low, np.inf), method="trf", x_scale="jac", xtol=1e-8,
                               ftol=1e-8, gtol=1e-8, max_nfev=100).message
    except _OutOfTime:
        status = "stopped"
    return (status, best["n"], best["cost"], dict(zip(names, best["x"] * scale)),
            time.perf_counter() - t0)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cap", type=float, default=10.0,
                        help="stop baseline (b) at this many times the JAX fit's time")
    parser.add_argument("--full", action="store_true", help="let baseline (b) finish")
    args = parser.parse_args(argv)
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
    cap = np.inf if args.full else args.cap * jax_fit.seconds
    fitted = list(jax_fit.parameters.index[jax_fit.parameters["fitted"]])
    status, evaluations, cost, values, seconds = scipy_fit(off, fitted, data, cap)
    errors = {n: values[n] / getattr(SPENCER_1997, n) - 1.0 for n in fitted}
    print(f"baseline (b), solve_ivp per test, the {len(fitted)} parameters of the JAX fit: "
          f"{evaluations} residual evaluations in {seconds:.0f} s "
          f"({seconds / max(evaluations, 1):.1f} s each), "
          f"{'stopped unfinished' if status == 'stopped' else 'returned: ' + status}; "
          f"best cost among them {cost:.6g} (JAX fit: {jax_fit.cost:.6g}); parameters "
          f"off the truth: " + ", ".join(f"{n} {e:+.1%}" for n, e in errors.items()))
    finished = status != "stopped"
    if finished:
        print(f"ratio (b), finite differences of a plain scipy simulation / JAX: "
              f"{seconds / jax_fit.seconds:.1f}x (both measured)")
    else:
        print(f"ratio (b), finite differences of a plain scipy simulation / JAX: at least "
              f"{seconds / jax_fit.seconds:.1f}x (measured: the baseline had not finished "
              f"when stopped)")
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

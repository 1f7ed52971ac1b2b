"""Damper models fitted to force measurements: :func:`fit_damper` and its result.

The force of every test is simulated from that test's own displacement,
velocity and current histories, the model's state starting from rest, by a
linearly implicit Rosenbrock scheme (stable for the stiff Bouc-Wen ``z``)
written as a JAX ``lax.scan`` over the samples; a bounded least-squares
problem (:func:`scipy.optimize.least_squares`, trust-region reflective) is
solved with the exact Jacobian of that simulation from ``jax.jacfwd``, from
several starts. JAX is an optional dependency (``pip install
mrcontrol[jax]``), imported when a fit runs; so is pandas.
"""

from __future__ import annotations

import time

import numpy as np

from ..blocks.checks import choice, integer, mapping, real, sequence
from ._replay import Problem, parameterisation, replay_function
from .model import as_damper_model
from .rig import check_test_data

__all__ = ["FitResult", "fit_damper"]

_CONDITIONS = ("waveform", "amplitude", "frequency")

#: Samples per test of the first fit on the tests' beginnings (see :func:`fit_damper`).
PRESOLVE_SAMPLES = 500
#: Largest number of residual evaluations of that first fit (it only brings the start
#: near the optimum: its slow last iterations are left to the full data).
PRESOLVE_NFEV = 20


def _batch(data, warmup):
    """Padded ``(G, T)`` arrays of the tests of a checked frame, and the residual mask."""
    groups = [g for _, g in data.groupby("test", sort=False)]
    size = max(len(g) for g in groups)
    out = {k: np.zeros((len(groups), size)) for k in ("velocity", "current", "step", "force",
                                                      "time", "displacement")}
    mask = np.zeros((len(groups), size), dtype=bool)
    for row, g in enumerate(groups):
        n = len(g)
        for key in ("velocity", "current", "force", "time", "displacement"):
            out[key][row, :n] = g[key].to_numpy()
        out["step"][row, :n - 1] = np.diff(out["time"][row, :n])
        out["current"][row, n:] = out["current"][row, n - 1]
        mask[row, :n] = out["time"][row, :n] >= out["time"][row, 0] + warmup
    out["tests"] = [g["test"].iloc[0] for g in groups]
    out["lengths"] = [len(g) for g in groups]
    out["conditions"] = [{c: g[c].iloc[0] for c in _CONDITIONS if c in g} for g in groups]
    return out, mask


class FitResult:
    """The result of :func:`fit_damper`.

    Attributes
    ----------
    model : DamperModel
        The fitted model, of the type of the model given, ready for
        :func:`mrcontrol.closed_loop` (with its inverse where the type has one).
    parameters : pandas.DataFrame
        One row per parameter (index: name): ``value``, ``start`` (of the best
        start), ``fitted`` (bool), ``std`` (standard error), ``ci_low``,
        ``ci_high`` (95 % confidence interval) and ``relative_std``; NaN
        statistics for fixed parameters.
    errors : pandas.DataFrame
        One row per test: ``test``, ``set`` (``"fit"`` or ``"validation"``),
        the test's conditions, ``nrmse`` (RMS force error over the test's
        force RMS) and ``pre_yield_nrmse`` (RMS error of the samples with
        ``|v|`` below ``pre_yield`` times the test's peak velocity, over the
        same force RMS).
    covariance : pandas.DataFrame
        Covariance of the fitted parameters, ``s^2 (J^T J)^+`` with ``J`` the
        Jacobian of the weighted residuals and ``s^2`` their variance.
    starts : pandas.DataFrame
        One row per start: ``cost``, ``nfev``, ``njev``, ``status`` of the
        full fit, ``presolve_nfev``, ``presolve_njev`` of the first fit on the
        tests' beginnings (0 where there was none).
    cost : float
        Half the sum of squared weighted residuals of the best start.
    seconds : float
        Wall time of the fit (compilation included).
    forces, validation_forces : dict
        Fitted force arrays by test id, of the fit and of the validation tests.
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self):
        worst = float(self.errors["nrmse"].max())
        return (f"FitResult({type(self.model).__name__}, {int(self.parameters['fitted'].sum())} "
                f"parameters, cost {self.cost:.4g}, worst test NRMSE {worst:.3%})")

    def poorly_identified(self, threshold=0.01):
        """Parameter combinations whose relative standard error exceeds ``threshold``.

        The eigenvectors of the covariance of the relative parameter changes
        ``dp / p``: a combination with a large standard error changes the
        fitted force little (the data do not pin it down); a parameter that
        appears in no such combination is well identified.

        Parameters
        ----------
        threshold : float, optional
            Relative standard error above which a combination is reported
            (default 0.01, i.e. 1 %).

        Returns
        -------
        pandas.DataFrame
            ``relative_std`` and ``combination`` (the weights, largest first,
            of the parameters in it, those above 0.1), largest error first.
        """
        import pandas as pd

        threshold = real(threshold, "threshold", low=0.0, low_open=True)
        names = list(self.covariance.index)
        value = self.parameters.loc[names, "value"].to_numpy()
        d = np.where(value != 0, np.abs(value), 1.0)
        rel = self.covariance.to_numpy() / np.outer(d, d)
        lam, vec = np.linalg.eigh(rel)
        rows = []
        for k in np.argsort(lam)[::-1]:
            s = float(np.sqrt(max(lam[k], 0.0)))
            if s <= threshold:
                break
            w = vec[:, k] * np.sign(vec[np.argmax(np.abs(vec[:, k])), k])
            terms = [f"{w[j]:+.2f} {names[j]}" for j in np.argsort(-np.abs(w)) if abs(w[j]) > 0.1]
            rows.append({"relative_std": s, "combination": " ".join(terms)})
        return pd.DataFrame(rows, columns=["relative_std", "combination"])

    def plot(self, tests=None, validation=False):
        """Measured and fitted force against displacement and against velocity, per test.

        Parameters
        ----------
        tests : sequence, optional
            Test ids to draw; default every test of the set.
        validation : bool, optional
            Draw the validation tests instead of the fit tests (default False).

        Returns
        -------
        control.ControlPlot
            ``cplt.axes`` of shape ``(len(tests), 2)``.
        """
        import control as ct
        import matplotlib.pyplot as plt

        label_set = "validation" if validation else "fit"
        frame = self.validation if validation else self.data
        if frame is None:
            raise ValueError("validation=True, but the fit had no validation data")
        forces = self.validation_forces if validation else self.forces
        frames = dict(list(frame.groupby("test", sort=False)))
        errors = self.errors[self.errors["set"] == label_set].set_index("test")
        tests = list(frames) if tests is None else sequence(tests, "tests")
        for t in tests:
            if t not in frames:
                raise ValueError(f"tests: no test {t!r} in the data (tests {list(frames)})")
        fig, axes = plt.subplots(len(tests), 2, figsize=(10, 2.4 * len(tests) + 0.6),
                                 layout="constrained", squeeze=False)
        lines = np.empty(axes.shape, dtype=object)
        for row, t in enumerate(tests):
            g = frames[t]
            label = errors.loc[t]
            for col, key in enumerate(("displacement", "velocity")):
                ax = axes[row, col]
                lines[row, col] = [
                    *ax.plot(g[key], g["force"], ".", ms=1.5, color="0.6", label="measured"),
                    *ax.plot(g[key], forces[t], lw=1.0, label="fitted")]
                ax.set_xlabel(f"{key} ({'m' if col == 0 else 'm/s'})")
                ax.set_ylabel("force (N)")
            axes[row, 0].set_title(f"test {t} ({label['set']}): NRMSE {label['nrmse']:.2%}",
                                   fontsize="small", loc="left")
        axes[0, 1].legend(loc="upper left", fontsize="small")
        return ct.ControlPlot(lines, axes, fig)


def fit_damper(model, data, *, fit=None, bounds=None, starts=3, weights=None,
               validation=None, warmup=0.0, pre_yield=0.1, substeps=None, jacobian="jax",
               seed=0, max_nfev=100):
    """Fit a damper model's parameters to test data.

    Parameters
    ----------
    model : DamperModel or class
        The model to fit, whose values are the first start: a
        :class:`~mrcontrol.damper.ChoiPolynomialDamper` (its 28 coefficients
        ``b_lower_0`` ... ``c_upper_6``, fit units: N, mm/s, A), a
        :class:`~mrcontrol.damper.SpencerBoucWen`, a
        :class:`~mrcontrol.damper.TanhDamper`, or a model of a user's whose
        numbers are a dataclass ``parameters`` (built as
        ``type(model)(parameters, i_max=...)``). A class is instantiated with
        its defaults.
    data : pandas.DataFrame
        Test data as :func:`~mrcontrol.damper.test_rig` returns or
        :func:`~mrcontrol.damper.read_test_data` reads (SI units).
    fit : sequence of str, optional
        Names of the parameters to fit; default all but those a model fixes
        (Spencer: ``A``, redundant with the scale of ``z``, and ``n``,
        ``u_max``), and but the coil filter's bandwidth (Spencer's ``eta``)
        where the current of every test is constant (it acts only through
        a change of the current). The others keep the model's values.
    bounds : dict, optional
        ``{name: (low, high)}``; default ``[0, inf)`` for the parameters that
        must not be negative, unbounded otherwise.
    starts : int or sequence of dict, optional
        Number of starts (default 3): the model's values, then random ones
        (each value times a log-uniform factor in [1/2, 2], seeded, kept
        within the bounds); or the starts themselves, ``{name: value}`` (a
        free parameter not named takes the model's value). The best fit wins.
        Where the longest test holds more than twice
        ``max(PRESOLVE_SAMPLES, shortest test)`` samples, each start is first
        fitted (at most ``PRESOLVE_NFEV`` evaluations) to the tests' first
        that many samples (a shorter simulation, so cheaper iterations), and
        the full fit starts from there.
    weights : dict or array_like, optional
        Extra weight per test ``{test: weight}`` or per sample (one per row
        of ``data``), >= 0. Each residual is divided by its test's force RMS
        first, so that every test counts in proportion to its length.
    validation : pandas.DataFrame, optional
        Held-out tests: simulated with the fitted model and reported in
        ``errors`` as ``set == "validation"``.
    warmup : float, optional
        Seconds at the start of each test left out of the residuals (the
        state still starts from rest at its first sample); default 0.
    pre_yield : float, optional
        Velocity fraction of the pre-yield error, in (0, 1); default 0.1.
    substeps : int, optional
        Rosenbrock (ROS3) steps per sample interval; default enough for steps
        of at most 0.25 ms for Spencer's model (4 at 1 kHz: forces within
        about 1e-4 of their RMS of the rig's LSODA) and Choi's (a quarter of
        its branch filter's time constant), one for the tanh model (its state
        is the measured displacement); by default the validation data gets
        its own, from its own sample intervals.
    jacobian : {"jax", "2-point", "3-point"}, optional
        ``"jax"`` (default): the exact Jacobian of the simulation, from
        ``jax.jacfwd``; the others are scipy's finite differences of the
        same simulation (for comparison). The covariance uses the Jacobian
        of the last iteration.
    seed : int, optional
        Seed of the random starts.
    max_nfev : int, optional
        Largest number of residual evaluations per start (default 100).

    Returns
    -------
    FitResult

    Raises
    ------
    TypeError
        If the model cannot be fitted or an argument has a wrong type.
    ValueError
        If the data are not test data (a missing column, NaN, time not
        increasing), ``fit`` or ``bounds`` name a parameter the model does
        not have, bounds exclude a start, the data hold a single current
        level while current-dependent parameters are fitted, or there are
        fewer residuals than parameters.

    Examples
    --------
    >>> from mrcontrol.damper import TanhDamper, fit_damper, test_rig
    >>> data = test_rig(TanhDamper(), amplitudes=[0.01], frequencies=[2.0],
    ...                 currents=[0.0, 2.0], sample_rate=500.0)
    >>> result = fit_damper(TanhDamper(), data, starts=1)
    >>> bool(result.errors["nrmse"].max() < 1e-6)
    True
    """
    import jax
    import pandas as pd
    from scipy import stats

    t_start = time.perf_counter()
    if isinstance(model, type):
        model = model()
    model = as_damper_model(model)
    par = parameterisation(model)
    data = check_test_data(data, "data")
    if validation is not None:
        validation = check_test_data(validation, "validation")
    values = par.values()
    if fit is None:
        steady = bool((data.groupby("test")["current"].nunique() == 1).all())
        free = tuple(n for n in par.default_fit if not (steady and n in par.transient))
    else:
        free = tuple(sequence(fit, "fit"))
    for name in free:
        if name not in values:
            raise ValueError(f"fit: {type(model).__name__} has no parameter {name!r}; its "
                             f"parameters are {list(values)}")
        if name in par.structural:
            raise ValueError(f"fit: {type(model).__name__}'s {name!r} shapes its equations "
                             "and cannot be fitted; set it in the model and fit the others")
    if len(set(free)) != len(free) or not free:
        raise ValueError(f"fit must name distinct parameters, at least one, got {list(free)}")
    bounds = mapping({} if bounds is None else bounds, "bounds")
    for name in bounds:
        if name not in values:
            raise ValueError(f"bounds: {type(model).__name__} has no parameter {name!r}")
        if name not in free:
            raise ValueError(f"bounds: parameter {name!r} is not fitted (fit={list(free)})")
    lows, highs = [], []
    for name in free:
        low, high = bounds.get(name, par.bounds(name))
        low = real(low, f"bounds[{name!r}][0]") if np.isfinite(low) else float(low)
        high = real(high, f"bounds[{name!r}][1]") if np.isfinite(high) else float(high)
        if not low < high:
            raise ValueError(f"bounds[{name!r}] must have low < high, got ({low}, {high})")
        lows.append(low)
        highs.append(high)
    lows, highs = np.array(lows), np.array(highs)
    levels = np.unique(data["current"].round(9))
    needs_levels = sorted(set(free) & par.current_dependent)
    if needs_levels and levels.size < 2:
        raise ValueError(
            f"data: the parameters {needs_levels} act through the current, and the data hold "
            f"a single current level ({levels.tolist()} A, {data['test'].nunique()} test(s)); "
            "give tests at two currents or more, or leave them out of fit")
    warmup = real(warmup, "warmup", low=0.0)
    pre_yield = real(pre_yield, "pre_yield", low=0.0, high=1.0, low_open=True, high_open=True)
    jacobian = choice(jacobian, "jacobian", ("jax", "2-point", "3-point"))
    max_nfev = integer(max_nfev, "max_nfev", low=1)
    rng = np.random.default_rng(integer(seed, "seed", low=0))
    scales = np.array([par.scale(n, values[n], data) for n in free])

    batch, mask = _batch(data, warmup)
    given = substeps is not None
    substeps = integer(substeps if given else _substeps(par, batch), "substeps", low=1,
                       high=1000)
    rms = np.sqrt(np.sum(np.where(mask, batch["force"] ** 2, 0.0), axis=1)
                  / np.maximum(mask.sum(axis=1), 1))
    w = 1.0 / np.maximum(rms, 1e-12)[:, None] * np.ones(mask.shape)
    w = w * _sample_weights(weights, data, batch, mask)
    index = np.flatnonzero(mask.ravel() & (w.ravel() > 0))
    if index.size <= len(free):
        raise ValueError(f"data: {index.size} weighted samples for {len(free)} parameters; "
                         "give more data")
    start_list = _starts(starts, free, values, lows, highs, rng)

    with jax.enable_x64(True):
        import jax.numpy as jnp

        solve = Problem(par, values, free, scales, (lows / scales, highs / scales),
                         substeps, jacobian, max_nfev)
        short = int(min(batch["lengths"]))
        presolve = max(short, PRESOLVE_SAMPLES)
        if max(batch["lengths"]) > 2 * presolve:
            # a first fit on every test's first samples (a shorter scan, cheaper by the
            # ratio of lengths), then the full data from its result: few full iterations
            cut = {k: v[:, :presolve] for k, v in batch.items()
                   if isinstance(v, np.ndarray)}
            first = solve.problem(cut, mask[:, :presolve], w[:, :presolve])
            presolved = [solve.run(first, start, tol=1e-5, max_nfev=PRESOLVE_NFEV)
                         for start in start_list]
        else:
            presolved = [None] * len(start_list)
        problem = solve.problem(batch, mask, w)
        runs = [(solve.run(problem, start if pre is None else
                           dict(zip(free, map(float, pre.x * scales)))), start, pre)
                for start, pre in zip(start_list, presolved)]
        best, best_start, _ = min(runs, key=lambda r: r[0].cost)
        forces = problem["forces"]
        theta = best.x
        jac = best.jac            # at best.x: the exact one, or finite differences
        fitted_forces = np.asarray(forces(jnp.asarray(theta)))
        fitted = {**values, **{n: float(theta[k] * scales[k]) for k, n in enumerate(free)}}
        val_forces = val_batch = vmask = None
        if validation is not None:
            val_batch, vmask = _batch(validation, warmup)
            # (by default the validation data's own sub-steps: its samples may be coarser)
            val_forces = np.asarray(jax.jit(replay_function(
                par, fitted, free, np.ones(len(free)), val_batch,
                substeps if given else integer(_substeps(par, val_batch), "substeps", low=1,
                                               high=1000)))(
                jnp.asarray([fitted[n] for n in free])))

    dof = max(index.size - len(free), 1)
    s2 = 2.0 * best.cost / dof
    cov = s2 * np.linalg.pinv(jac.T @ jac) * np.outer(scales, scales)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    q = float(stats.t.ppf(0.975, dof))
    table = pd.DataFrame({"value": [fitted[n] for n in values],
                          "start": [best_start.get(n, values[n]) for n in values],
                          "fitted": [n in free for n in values]}, index=list(values))
    table["std"] = np.nan
    table.loc[list(free), "std"] = std
    table["ci_low"] = table["value"] - q * table["std"]
    table["ci_high"] = table["value"] + q * table["std"]
    table["relative_std"] = table["std"] / table["value"].abs()
    errors, fit_forces = _errors(batch, mask, fitted_forces, "fit", pre_yield)
    more_forces = None
    if validation is not None:
        more, more_forces = _errors(val_batch, vmask, val_forces, "validation", pre_yield)
        errors = pd.concat([errors, more], ignore_index=True)
    return FitResult(
        model=par.build({n: fitted[n] for n in values}, data), parameters=table,
        errors=errors, covariance=pd.DataFrame(cov, index=list(free), columns=list(free)),
        starts=pd.DataFrame([{"cost": r.cost, "nfev": r.nfev, "njev": r.njev,
                              "status": r.status,
                              "presolve_nfev": 0 if pre is None else pre.nfev,
                              "presolve_njev": 0 if pre is None else pre.njev}
                             for r, _, pre in runs]),
        cost=float(best.cost), seconds=time.perf_counter() - t_start, forces=fit_forces,
        validation_forces=more_forces,
        data=data, validation=validation, success=bool(best.success), message=best.message)


def _substeps(par, batch):
    """Replay sub-steps per sample that keep the model's largest step (1 if it has none)."""
    if par.max_step is None:
        return 1
    return int(np.ceil(float(np.max(batch["step"])) / par.max_step - 1e-9))


def _sample_weights(weights, data, batch, mask):
    """The user's extra weights as a ``(G, T)`` array (1 where none are given)."""
    out = np.ones(mask.shape)
    if weights is None:
        return out
    if isinstance(weights, dict):
        for test, value in weights.items():
            if test not in batch["tests"]:
                raise ValueError(f"weights: no test {test!r} in the data "
                                 f"(tests {batch['tests']})")
            out[batch["tests"].index(test)] = real(value, f"weights[{test!r}]", low=0.0)
        return out
    from ..blocks.checks import real_array

    values = real_array(weights, "weights", low=0.0)
    if values.shape != (len(data),):
        raise ValueError(f"weights must be a dict by test or one weight per row of data "
                         f"({len(data)}), got shape {values.shape}")
    for row, (_, g) in enumerate(data.groupby("test", sort=False)):
        out[row, :len(g)] = values[g.index.to_numpy()]
    return out


def _starts(starts, free, values, lows, highs, rng):
    """The start values: the model's, then random ones, or the user's."""
    def inside(name, value, k):
        if not lows[k] <= value <= highs[k]:
            raise ValueError(f"bounds of {name!r}, ({lows[k]}, {highs[k]}), exclude its start "
                             f"value {value!r}")
        return value

    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        count = integer(starts, "starts", low=1, high=1000)
        first = {n: inside(n, values[n], k) for k, n in enumerate(free)}
        out = [first]
        for _ in range(count - 1):
            factor = np.exp(rng.uniform(-np.log(2.0), np.log(2.0), len(free)))
            v = np.array([first[n] for n in free]) * factor
            span = np.where(np.isfinite(highs - lows), highs - lows, 0.0)
            v = np.clip(v, lows + 1e-6 * span, highs - 1e-6 * span)
            out.append(dict(zip(free, map(float, v))))
        return out
    out = []
    for j, start in enumerate(sequence(starts, "starts")):
        start = mapping(start, f"starts[{j}]")
        for name in start:
            if name not in free:
                raise ValueError(f"starts[{j}]: {name!r} is not a fitted parameter "
                                 f"(fit={list(free)})")
        out.append({n: inside(n, real(start.get(n, values[n]), f"starts[{j}][{n!r}]"), k)
                    for k, n in enumerate(free)})
    if not out:
        raise ValueError("starts must hold at least one start")
    return out


def _errors(batch, mask, forces, label, pre_yield):
    """Per-test error rows and the fitted force arrays by test."""
    import pandas as pd

    rows, out = [], {}
    for row, test in enumerate(batch["tests"]):
        n = batch["lengths"][row]
        m = mask[row, :n]
        measured, fitted = batch["force"][row, :n], forces[row, :n]
        v = np.abs(batch["velocity"][row, :n])
        rms = np.sqrt(np.mean(measured[m] ** 2))
        err = (fitted - measured)[m]
        slow = v[m] < pre_yield * np.max(v[m])
        rows.append({"test": test, "set": label, **batch["conditions"][row],
                     "current": float(batch["current"][row, 0]),
                     "nrmse": float(np.sqrt(np.mean(err ** 2)) / rms),
                     "pre_yield_nrmse": float(np.sqrt(np.mean(err[slow] ** 2)) / rms)
                     if slow.any() else np.nan})
        out[test] = fitted
    return pd.DataFrame(rows), out

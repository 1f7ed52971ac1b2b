"""Replaying test data through a damper model with free parameters (private).

The pieces of :func:`mrcontrol.damper.fit_damper`:

- *parameterisations*: which numbers of a model are its parameters, their
  scales and default bounds, a model computing with any values (JAX tracers
  too) and the validated model built from fitted values. One serves every
  model whose numbers are a dataclass ``parameters`` attribute (Spencer's
  Bouc-Wen, the tanh model, a user's model built as
  ``type(model)(parameters, i_max=...)``), one the Choi polynomial.
- :func:`replay_function`: the forces of a batch of tests simulated from
  their own displacement, velocity and current histories, from rest, as a
  JAX function of the scaled parameters: a ``lax.scan`` over the samples of
  the linearly implicit three-stage Rosenbrock scheme ROS3 (Sandu et al.
  1997, L-stable, third order) on the model's ``derivative_xp``, with the
  exact state Jacobian of every test (``jax.jvp``) and the motion between
  samples the cubic Hermite interpolant of displacement and velocity. It is
  stable at any step for the stiff Bouc-Wen ``z``, and ``jax.jacfwd``
  differentiates it exactly (the state Jacobian included).
- :class:`Problem`: the compiled residual and Jacobian of a batch of tests,
  and one bounded least-squares run.
"""

from __future__ import annotations

import copy
import dataclasses
import types

import numpy as np

from .choi import ChoiPolynomialDamper
from .coefficients import ChoiCoefficients

__all__ = ["parameterisation", "replay_function", "Problem"]

#: ROS3 (Sandu, Verwer, Blom et al. 1997; order 3, L-stable) in the form of
#: Hairer and Wanner (IV.7.25): ``W = I / (gamma h) - J``, stages
#: ``W k_i = f(x + sum_j a_ij k_j) + sum_j (c_ij / h) k_j + h gammas_i df/dt``,
#: ``x_new = x + sum_i m_i k_i``; ``a = (a21, a31, a32)``, ``c`` likewise.
ROS3_GAMMA = 0.43586652150845899941601945119356
ROS3_A = (1.0, 1.0, 0.0)
ROS3_C = (-1.0156171083877702091975600115545, 4.0759956452537699824805835358067,
          9.2076794298330791242156818474003)
ROS3_M = (1.0, 6.1697947043828245592553615689730, -0.42772256543218573326238373806514)
ROS3_GAMMAS = (ROS3_GAMMA, 0.24291996454816804366592249683314,
               2.1851380027664058511513169485832)
ROS3_ALPHA = (ROS3_GAMMA, ROS3_GAMMA)


class DataclassParameters:
    """The fields of a model's dataclass ``parameters`` as its free parameters."""

    #: Fields never fitted by default, by model class name, and why.
    FIXED = {"SpencerBoucWen": ("A", "n", "u_max"), }
    #: Fields that shape the model's equations (Bouc-Wen's exponent ``n`` picks
    #: how the power is computed), which a fit cannot vary.
    STRUCTURAL = {"SpencerBoucWen": ("n",)}
    #: Fields that act only through the current (need two current levels).
    CURRENT = ("c0b", "c1b", "alpha_b", "eta", "c1", "alpha1")
    #: Fields that act only through a change of the current within a test (the
    #: coil filter's bandwidth): fitted by default only where a test has one.
    TRANSIENT = ("eta",)
    #: Largest replay step (s) by model class name; None: the state needs none.
    MAX_STEP = {"SpencerBoucWen": 2.5e-4, "TanhDamper": None}
    #: Fields that may be negative (default bounds (-inf, inf)).
    SIGNED = ("x0", "k", "delta", "f0")

    def __init__(self, model):
        self.model = model
        self.names = tuple(f.name for f in dataclasses.fields(model.parameters))
        fixed = self.FIXED.get(type(model).__name__, ())
        self.default_fit = tuple(n for n in self.names if n not in fixed)
        self.structural = frozenset(self.STRUCTURAL.get(type(model).__name__, ()))
        self.current_dependent = frozenset(n for n in self.names if n in self.CURRENT)
        self.transient = frozenset(n for n in self.names if n in self.TRANSIENT)
        self.max_step = self.MAX_STEP.get(type(model).__name__, 2.5e-4)

    def values(self):
        return {n: float(getattr(self.model.parameters, n)) for n in self.names}

    def scale(self, name, value, data):
        return abs(value) if value != 0 else 1.0

    def bounds(self, name):
        return (-np.inf, np.inf) if name in self.SIGNED else (0.0, np.inf)

    def traced(self, values):
        out = copy.copy(self.model)
        out.parameters = types.SimpleNamespace(**values)
        return out

    def build(self, values, data):
        parameters = dataclasses.replace(self.model.parameters, **values)
        return type(self.model)(parameters, i_max=self.model.i_max)


class _TracedChoi(ChoiPolynomialDamper):
    """A Choi model whose coefficients may be JAX tracers (no validation)."""

    @property
    def _blend_matrix(self):
        from ..blocks.declaration import namespace

        rows = self._rows
        xp = namespace(*[c for r in rows for c in r])
        # (the rows are in ChoiParameters.BRANCHES order: b_lower, c_lower, b_upper, c_upper)
        lb, lc, ub, uc = (xp.stack([xp.asarray(c) for c in r]) for r in rows)
        return xp.stack([lb, ub - lb, lc, uc - lc])


class ChoiParameters:
    """The 28 coefficients ``b_k, c_k`` of both branches of a Choi model."""

    BRANCHES = ("b_lower", "c_lower", "b_upper", "c_upper")

    def __init__(self, model):
        self.model = model
        self.names = tuple(f"{b}_{k}" for b in self.BRANCHES for k in range(7))
        self.default_fit = self.names
        self.structural = frozenset()
        self.current_dependent = frozenset(n for n in self.names if n.startswith("c_"))
        self.transient = frozenset()
        self.max_step = 2.5e-4              # a quarter of the branch filter's tau

    def values(self):
        c = self.model.coefficients
        return {f"{b}_{k}": float(getattr(c, b)[k]) for b in self.BRANCHES for k in range(7)}

    def scale(self, name, value, data):
        # force scale over the k-th power of the largest velocity of the data, in mm/s
        v_mm = 1000.0 * max(float(np.max(np.abs(data["velocity"]))), 1e-3)
        force = max(float(np.sqrt(np.mean(np.square(data["force"])))), 1.0)
        return force / v_mm ** int(name.rsplit("_", 1)[1])

    def bounds(self, name):
        return (-np.inf, np.inf)

    def _v_fit(self, data):
        return max(float(np.max(np.abs(data["velocity"]))) * 1.05, self.model.v_fit)

    def traced(self, values, v_fit=100.0):
        out = copy.copy(self.model)
        out.__class__ = _TracedChoi
        out._rows = [[values[f"{b}_{k}"] for k in range(7)] for b in self.BRANCHES]
        out.v_fit, out.extrapolation, out.beyond_slope = v_fit, "hold", 0.0
        return out

    def build(self, values, data):
        rows = {b: tuple(values[f"{b}_{k}"] for k in range(7)) for b in self.BRANCHES}
        coefficients = ChoiCoefficients(name="fitted", description="fitted by fit_damper",
                                        **rows)
        return ChoiPolynomialDamper(coefficients, i_max=self.model.i_max,
                                    v_fit=self._v_fit(data), extrapolation="viscous")


def parameterisation(model):
    """The parameterisation of a damper model, or a TypeError saying what is supported."""
    if isinstance(model, ChoiPolynomialDamper):
        return ChoiParameters(model)
    parameters = getattr(model, "parameters", None)
    if dataclasses.is_dataclass(parameters) and not isinstance(parameters, type):
        return DataclassParameters(model)
    raise TypeError(
        f"model must be a ChoiPolynomialDamper or a damper model whose numbers are a "
        f"dataclass 'parameters' attribute (SpencerBoucWen, TanhDamper), built as "
        f"type(model)(parameters, i_max=...); got {type(model).__name__}")


def replay_function(par, values, free, scales, batch, substeps):
    """``theta -> forces (G, T)`` of a batch of tests, for scaled free parameters.

    Parameters
    ----------
    par : parameterisation
    values : dict
        Values of every parameter (the fixed ones are used as they are).
    free : tuple of str
        The free parameters, in the order of ``theta``.
    scales : ndarray
        ``value = theta * scale`` for the free ones.
    batch : dict
        ``velocity``, ``displacement``, ``current``, ``step`` of shape
        ``(G, T)`` (``step[:, k]`` the time from sample ``k`` to ``k + 1``; 0
        in the padding).
    substeps : int
        ROS3 steps per sample interval.

    Returns
    -------
    callable
        A JAX function (call it under ``jax.enable_x64(True)``).

    Notes
    -----
    Between samples the motion is the cubic Hermite interpolant of the
    measured displacement and velocity (the velocity its derivative, of
    third order); each substep is one ROS3 step with the exact state
    Jacobian of every test (``jax.jvp``, one per state) and the rate of the
    right-hand side through the velocity, so the replay is of third order
    and the derivative of the replay is exact (``jax.jacfwd`` differentiates
    the Jacobian too: the model's right-hand side must be twice
    differentiable almost everywhere, without NaN).
    """
    import jax
    import jax.numpy as jnp

    fixed = {k: v for k, v in values.items() if k not in free}
    v_fit = 1.05 * float(np.max(np.abs(batch["velocity"]))) + 1e-3
    traced_kwargs = {"v_fit": v_fit} if isinstance(par, ChoiParameters) else {}
    velocity = np.asarray(batch["velocity"], dtype=float)
    current = np.asarray(batch["current"], dtype=float)
    step = np.asarray(batch["step"], dtype=float)
    v_next = np.concatenate([velocity[:, 1:], velocity[:, -1:]], axis=1)
    # a state named "x" is the piston displacement from the start: set it from the data
    names = tuple(par.model.state_names)
    ix = names.index("x") if "x" in names else None
    x_now = np.asarray(batch["displacement"], dtype=float)
    x_now = x_now - x_now[:, :1]
    x_next = np.concatenate([x_now[:, 1:], x_now[:, -1:]], axis=1)
    n_states = len(par.model.state_names)
    g = velocity.shape[0]
    a21, a31, a32 = ROS3_A
    c21, c31, c32 = ROS3_C
    m1, m2, m3 = ROS3_M
    gam1, gam2, gam3 = ROS3_GAMMAS
    al2, al3 = ROS3_ALPHA

    def forces(theta):
        model = par.traced({**fixed, **{n: theta[k] * scales[k] for k, n in enumerate(free)}},
                           **traced_kwargs)
        if not n_states:
            return model.force_xp(jnp.zeros((0, g, velocity.shape[1])), velocity, current)

        keep = [j for j in range(n_states) if j != ix]      # the integrated states
        m = len(keep)
        eye = jnp.eye(m)
        units = jnp.broadcast_to(eye[:, :, None], (m, m, g))

        def full(r, motion, s):
            """The model's state: the integrated ones and the displacement at ``s``."""
            if ix is None:
                return r
            return jnp.concatenate([r[:ix], motion.position(s)[None], r[ix:]])

        def rate(r, motion, s, i):
            """Their derivative at the fraction ``s`` of the sample interval."""
            d = model.derivative_xp(full(r, motion, s), motion(s)[0], i)
            return d if ix is None else jnp.concatenate([d[:ix], d[ix + 1:]])

        def ros3(r, motion, s0, ds, i):
            """One ROS3 step from the fraction s0 of the sample interval, of length ds."""
            h = ds * motion.h
            h_safe = jnp.where(h > 0, h, 1.0)
            # the rate through the motion (df/dt) and the exact state Jacobian of
            # every test, (m, m, G): column c in [:, c]
            f0, f_s = jax.jvp(lambda s: rate(r, motion, s, i), (s0,), (1.0,))
            f_t = f_s / jnp.where(motion.h > 0, motion.h, 1.0)
            jac = jax.vmap(lambda u: jax.jvp(lambda q: rate(q, motion, s0, i), (r,), (u,))[1],
                           out_axes=1)(units)
            inverse = _inverse(eye[:, :, None] / (ROS3_GAMMA * h_safe) - jac)

            def solve(y):
                return jnp.einsum("ijg,jg->ig", inverse, y)

            k1 = solve(f0 + (gam1 * h_safe) * f_t)
            k2 = solve(rate(r + a21 * k1, motion, s0 + al2 * ds, i)
                       + (c21 / h_safe) * k1 + (gam2 * h_safe) * f_t)
            k3 = solve(rate(r + a31 * k1 + a32 * k2, motion, s0 + al3 * ds, i)
                       + (c31 / h_safe) * k1 + (c32 / h_safe) * k2 + (gam3 * h_safe) * f_t)
            return jnp.where(h > 0, r + m1 * k1 + m2 * k2 + m3 * k3, r)

        def body(r, inputs):
            v0, v1, i, h, x0, x1 = inputs
            motion = _Hermite(x0, x1, v0, v1, h)
            force = model.force_xp(full(r, motion, 0.0), v0, i)

            def substep(k, r):
                return ros3(r, motion, k / substeps, 1.0 / substeps, i)

            return jax.lax.fori_loop(0, substeps, substep, r), force

        _, out = jax.lax.scan(body, jnp.zeros((m, g)),
                              (velocity.T, v_next.T, current.T, step.T, x_now.T, x_next.T))
        return out.T

    return forces


class Problem:
    """The least-squares problems of a fit: residual and Jacobian functions, and a run."""

    def __init__(self, par, values, free, scales, bounds, substeps, jacobian, max_nfev):
        self.par, self.values, self.free, self.scales = par, values, free, scales
        self.bounds, self.substeps, self.jacobian = bounds, substeps, jacobian
        self.max_nfev = max_nfev

    def problem(self, batch, mask, w):
        """Compiled residual and Jacobian of the tests of ``batch`` (under enable_x64)."""
        import jax
        import jax.numpy as jnp

        index = np.flatnonzero(mask.ravel() & (w.ravel() > 0))
        forces = replay_function(self.par, self.values, self.free, self.scales, batch,
                                 self.substeps)
        measured = jnp.asarray(batch["force"].ravel()[index])
        weight = jnp.asarray(w.ravel()[index])

        def residual(theta):
            return (forces(theta).ravel()[index] - measured) * weight

        return {"residual": jax.jit(residual), "jacobian": jax.jit(jax.jacfwd(residual)),
                "forces": forces}

    def run(self, problem, start, tol=1e-8, max_nfev=None):
        """``scipy.optimize.least_squares`` from a start ``{name: value}``."""
        import jax.numpy as jnp
        from scipy import optimize

        fun, jac_fun = problem["residual"], problem["jacobian"]
        theta0 = np.array([start[n] for n in self.free]) / self.scales
        return optimize.least_squares(
            lambda th: np.asarray(fun(jnp.asarray(th))), theta0,
            jac=(lambda th: np.asarray(jac_fun(jnp.asarray(th)))) if self.jacobian == "jax"
            else self.jacobian, bounds=self.bounds, method="trf", x_scale="jac",
            max_nfev=min(self.max_nfev, max_nfev or self.max_nfev), xtol=tol, ftol=tol, gtol=tol)


class _Hermite:
    """The cubic Hermite motion of one sample interval, at a fraction ``s`` of it."""

    def __init__(self, x0, x1, v0, v1, h):
        self.x0, self.x1, self.v0, self.v1, self.h = x0, x1, v0, v1, h

    def position(self, s):
        h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
        h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
        return h00 * self.x0 + h10 * self.h * self.v0 + h01 * self.x1 + h11 * self.h * self.v1

    def __call__(self, s):
        """Velocity and acceleration at the fraction ``s``."""
        import jax.numpy as jnp

        h_safe = jnp.where(self.h > 0, self.h, 1.0)
        d00, d10, d01, d11 = 6 * s ** 2 - 6 * s, 3 * s ** 2 - 4 * s + 1, 6 * s - 6 * s ** 2, \
            3 * s ** 2 - 2 * s
        dd00, dd10, dd01, dd11 = 12 * s - 6, 6 * s - 4, 6 - 12 * s, 6 * s - 2
        v = (d00 * self.x0 + d01 * self.x1) / h_safe + d10 * self.v0 + d11 * self.v1
        a = ((dd00 * self.x0 + dd01 * self.x1) / h_safe + dd10 * self.v0
             + dd11 * self.v1) / h_safe
        return jnp.where(self.h > 0, v, self.v0), jnp.where(self.h > 0, a, 0.0)


def _inverse(m):
    """Inverses of a batch of small matrices ``(n, n, G)``, by Gauss-Jordan.

    Vectorised over the tests (a handful of array operations per pivot,
    cheap to differentiate), without pivoting: the replay's
    ``W = I / (gamma h) - J`` is dominated by its diagonal at the replay's
    steps.
    """
    import jax.numpy as jnp

    n = m.shape[0]
    a = jnp.concatenate([m, jnp.broadcast_to(jnp.eye(n)[:, :, None], m.shape)], axis=1)
    for k in range(n):
        row = a[k] / a[k, k]
        a = (a - a[:, k:k + 1] * row[None]).at[k].set(row)
    return a[:, n:]

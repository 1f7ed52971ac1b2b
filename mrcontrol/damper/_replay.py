"""Replaying test data through a damper model with free parameters (private).

Two pieces of :func:`mrcontrol.damper.fit_damper`:

- *parameterisations*: which numbers of a model are its parameters, their
  scales and default bounds, a model computing with any values (JAX tracers
  too) and the validated model built from fitted values. One serves every
  model whose numbers are a dataclass ``parameters`` attribute (Spencer's
  Bouc-Wen, the tanh model, a user's model built as
  ``type(model)(parameters, i_max=...)``), one the Choi polynomial.
- :func:`replay_function`: the forces of a batch of tests simulated from
  their own velocity and current histories, from rest, as a JAX function of
  the scaled parameters: a ``lax.scan`` over the samples of a linearly
  implicit two-stage Rosenbrock scheme (ROS2, Verwer et al. 1999, L-stable,
  second order) on the model's ``derivative_xp``, whose state Jacobian comes
  from ``jax.jvp``. It is stable at any step for the stiff Bouc-Wen ``z``,
  and ``jax.jacfwd`` differentiates it.
"""

from __future__ import annotations

import copy
import dataclasses
import types

import numpy as np

from .choi import ChoiPolynomialDamper
from .coefficients import ChoiCoefficients

__all__ = ["parameterisation", "replay_function", "GAMMA_ROS2"]

#: The ROS2 constant, 1 + 1/sqrt(2).
GAMMA_ROS2 = 1.0 + 1.0 / np.sqrt(2.0)


class DataclassParameters:
    """The fields of a model's dataclass ``parameters`` as its free parameters."""

    #: Fields never fitted by default, by model class name, and why.
    FIXED = {"SpencerBoucWen": ("A", "n", "u_max"), }
    #: Fields that act only through the current (need two current levels).
    CURRENT = ("c0b", "c1b", "alpha_b", "eta", "c1", "alpha1")
    #: Largest replay step (s) by model class name; None: the state needs none.
    MAX_STEP = {"SpencerBoucWen": 1.25e-4, "TanhDamper": None}
    #: Fields that may be negative (default bounds (-inf, inf)).
    SIGNED = ("x0", "k", "delta", "f0")

    def __init__(self, model):
        self.model = model
        self.names = tuple(f.name for f in dataclasses.fields(model.parameters))
        fixed = self.FIXED.get(type(model).__name__, ())
        self.default_fit = tuple(n for n in self.names if n not in fixed)
        self.current_dependent = frozenset(n for n in self.names if n in self.CURRENT)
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
        lb, ub, lc, uc = (xp.stack([xp.asarray(c) for c in r]) for r in rows)
        return xp.stack([lb, ub - lb, lc, uc - lc])


class ChoiParameters:
    """The 28 coefficients ``b_k, c_k`` of both branches of a Choi model."""

    BRANCHES = ("b_lower", "c_lower", "b_upper", "c_upper")

    def __init__(self, model):
        self.model = model
        self.names = tuple(f"{b}_{k}" for b in self.BRANCHES for k in range(7))
        self.default_fit = self.names
        self.current_dependent = frozenset(n for n in self.names if n.startswith("c_"))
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
        ``velocity``, ``current``, ``step`` of shape ``(G, T)`` (``step[:, k]``
        the time from sample ``k`` to ``k + 1``; 0 in the padding).
    substeps : int
        ROS2 steps per sample interval.

    Returns
    -------
    callable
        A JAX function (call it under ``jax.enable_x64(True)``).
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

    def forces(theta):
        model = par.traced({**fixed, **{n: theta[k] * scales[k] for k, n in enumerate(free)}},
                           **traced_kwargs)
        if not n_states:
            return model.force_xp(jnp.zeros((0, g, velocity.shape[1])), velocity, current)

        def f(state, v, i):
            return model.derivative_xp(state, v, i)

        eye = jnp.eye(n_states)
        units = [jnp.broadcast_to(eye[j][:, None], (n_states, g)) for j in range(n_states)]

        def ros2(state, v0, v1, i, h, diag):
            w = 1.0 - (GAMMA_ROS2 * h) * diag
            k1 = f(state, v0, i) / w
            k2 = (f(state + h * k1, v1, i) - 2.0 * k1) / w
            return state + h * (1.5 * k1 + 0.5 * k2)

        def body(state, inputs):
            v0, v1, i, h, x0, x1 = inputs
            if ix is not None:
                state = state.at[ix].set(x0)
            force = model.force_xp(state, v0, i)
            dh = h / substeps
            # W from the diagonal of the state Jacobian at the sample, for all its
            # substeps (ROS2 is of order 2 for any W), held constant under jacfwd: no
            # second derivatives of the model
            diag = jax.lax.stop_gradient(sum(
                jax.jvp(lambda s: f(s, v0, i), (state,), (u,))[1] * u for u in units))

            def substep(s, state):
                a, b = s / substeps, (s + 1) / substeps
                state = ros2(state, v0 + a * (v1 - v0), v0 + b * (v1 - v0), i, dh, diag)
                if ix is not None:
                    state = state.at[ix].set(x0 + b * (x1 - x0))
                return state

            state = jax.lax.fori_loop(0, substeps, substep, state)
            return state, force

        _, out = jax.lax.scan(body, jnp.zeros((n_states, g)),
                              (velocity.T, v_next.T, current.T, step.T, x_now.T, x_next.T))
        return out.T

    return forces

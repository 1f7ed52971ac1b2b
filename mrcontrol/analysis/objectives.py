"""Metrics as differentiable objectives: the registry's names, evaluated on sampled arrays.

:func:`objective_metric` turns a metric name of :data:`mrcontrol.METRICS`
into an :class:`ObjectiveMetric`: the signal it reads and the same value
computed on an array of samples, in numpy or inside a JAX trace. The
quadratic ones (an RMS of a signal, or of a linearly filtered signal) are
also what the active lower bound (:mod:`mrcontrol.analysis.bound`)
solves exactly by least squares:

- ``"rms:<signal>"``: RMS of the samples;
- ``"a_w"`` or ``"a_w:<signal>"``: RMS of the Wk-weighted signal (ISO 2631-1,
  the seat acceleration ``a_p`` by default), the weighting applied as the
  convolution with the impulse response of the very filter that
  :func:`mrcontrol.metrics.apply_weighting` runs
  (:func:`mrcontrol.metrics.weighting_sos`, at rest before the first
  sample), so the value equals :func:`mrcontrol.metrics.weighted_rms`;
- ``"tyre_load_ratio"``: RMS of ``tyre_force`` over the static tyre load.

Any other traceable metric of the registry (``"peak:<signal>"``, a user's
per-signal reduction) is evaluated by its own reduction; it is
differentiable but not quadratic. Metrics that are neither (``"vdv"``,
``"mtvv"``, ``"crest_factor"``, ``"power"``, ...) are refused by name.

The module also compiles the penalised objective of a current trajectory
that :func:`mrcontrol.optimal_current` minimises (its value and reverse-mode
gradient through the JAX engine, once per system structure).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from ..engine.backends import jax_arguments, jax_function
from ..metrics.registry import METRICS, get_metric, traceable_metrics
from ..metrics.roadholding import static_tyre_load
from ..metrics.weighting import weighting_sos

__all__ = ["ObjectiveMetric", "objective_metric", "objective_metrics"]


#: Shorthands of a constraint key for the metric it stands for.
_ALIASES = {"suspension_travel": "rms:suspension_travel"}


@dataclass(frozen=True)
class ObjectiveMetric:
    """A registry metric as a function of one signal's samples.

    Attributes
    ----------
    name : str
        The registry name (``"a_w:a_p"``, ``"rms:suspension_travel"``, ...).
    signal : str
        The output it reads.
    impulse : numpy.ndarray or None
        Impulse response of the linear filter applied before the RMS (the
        Wk weighting), one value per sample; ``None`` for none.
    scale : float
        Factor on the RMS (``1 / static load`` for ``"tyre_load_ratio"``).
    quadratic : bool
        Whether the metric is ``scale * RMS(filter(signal))`` (its square is
        a quadratic form of the samples).
    reduction : callable or None
        For a metric that is not quadratic: the registry's reduction.
    sos : numpy.ndarray or None
        The filter as second-order sections (:func:`scipy.signal.sosfilt`).
    """

    name: str
    signal: str
    impulse: np.ndarray | None = None
    scale: float = 1.0
    quadratic: bool = True
    reduction: object = None
    sos: np.ndarray | None = None

    def filtered(self, values, xp=np):
        """The samples through the metric's filter (``values`` itself without one)."""
        if self.impulse is None:
            return values
        n = values.shape[-1]
        size = 1 << (2 * n - 1).bit_length()
        spectrum = xp.fft.rfft(xp.asarray(self.impulse[:n]), size)
        return xp.fft.irfft(xp.fft.rfft(values, size) * spectrum, size)[..., :n]

    def __call__(self, values, xp=np):
        """The metric of samples ``values`` (time along the last axis), numpy or JAX."""
        if not self.quadratic:
            return self.reduction(values)
        w = self.filtered(values, xp)
        return self.scale * xp.sqrt(xp.mean(w * w, axis=-1))


def _weighting(dt, n_samples):
    """Sections and impulse response (``n_samples`` values) of the discrete Wk weighting."""
    sos = weighting_sos("Wk", 1.0 / dt)
    impulse = np.zeros(n_samples)
    impulse[0] = 1.0
    return sos, scipy.signal.sosfilt(sos, impulse)


def objective_metric(name, dt, n_samples, *, labels=None, params=None, car=None,
                     argument="metric"):
    """The :class:`ObjectiveMetric` of a registry name, checked.

    Parameters
    ----------
    name : str
        A metric of the registry (see the module notes for which ones).
    dt : float
        Sample period (s) of the signal the metric will see.
    n_samples : int
        Number of samples.
    labels : sequence of str, optional
        The system's outputs: the metric's signal must be one of them.
    params, car : optional
        python-control parameters or a car, for the static load of
        ``"tyre_load_ratio"`` (:func:`mrcontrol.metrics.static_tyre_load`).
    argument : str, optional
        The argument named in errors.

    Returns
    -------
    ObjectiveMetric

    Raises
    ------
    ValueError
        If the metric is not registered, not differentiable, or reads a
        signal the system lacks; the message names ``argument``.
    TypeError
        If ``name`` is not a string.
    """
    if not isinstance(name, str):
        raise TypeError(f"{argument} must be a metric name of the registry, got {name!r}")
    name = _ALIASES.get(name, name)
    try:
        entry = get_metric(name)
    except ValueError as error:
        raise ValueError(f"{argument}: {str(error).removeprefix('name: ')}") from None
    base = name.partition(":")[0]
    if base == "a_w":
        sos, impulse = _weighting(dt, n_samples)
        metric = ObjectiveMetric(entry.name, entry.signal, impulse, sos=sos)
    elif base == "rms":
        metric = ObjectiveMetric(entry.name, entry.signal)
    elif base == "tyre_load_ratio":
        load = static_tyre_load(car, params=params)
        metric = ObjectiveMetric(entry.name, "tyre_force", scale=1.0 / float(load))
    elif entry.traceable:
        metric = ObjectiveMetric(entry.name, entry.signal, quadratic=False,
                                 reduction=entry.reduction)
    else:
        usable = ["a_w", "a_w:<signal>", "tyre_load_ratio",
                  *[t for t in traceable_metrics() if t.partition(":")[0] in METRICS]]
        raise ValueError(f"{argument}: metric {name!r} is not differentiable by the engine; "
                         f"differentiable metrics are {', '.join(dict.fromkeys(usable))}")
    if metric.signal is None:
        raise ValueError(f"{argument}: metric {name!r} needs a signal, e.g. '{base}:a_p'")
    if labels is not None and metric.signal not in labels:
        raise ValueError(f"{argument}: metric {name!r} reads {metric.signal!r}, which the "
                         f"system does not output; its outputs are {', '.join(labels)}")
    return metric


def objective_metrics(names, dt, n_samples, **options):
    """Several :func:`objective_metric` at once: ``{name: ObjectiveMetric}`` in order."""
    return {n: objective_metric(n, dt, n_samples, **options) for n in names}


_COMPILED = {}


def _objective(graph, rows, solver, column, kinds):
    """``value_and_grad`` of the penalised objective, compiled once per structure."""
    key = (graph.key, rows, solver, column, kinds)
    if key in _COMPILED:
        return _COMPILED[key]
    import jax
    import jax.numpy as jnp

    run = jax_function(graph, rows, False, "stacked", solver=solver)

    def values(theta, idx_stage, idx_sample, args, spectra, scales):
        x0, params, time, starts, steps, ends, flags, stage, sample = args
        stage = stage.at[..., column, 0].set(theta[idx_stage])
        sample = sample.at[:, column, 0].set(theta[idx_sample])
        ys, _ = run(x0, params, time, starts, steps, ends, flags, stage, sample)
        out = []
        for k, (kind, reduction) in enumerate(kinds):
            y = ys[:, k, 0]
            if kind == "reduce":
                out.append(reduction(y))
                continue
            if kind == "filtered":
                size = spectra[k].shape[0] * 2 - 2
                y = jnp.fft.irfft(jnp.fft.rfft(y, size) * spectra[k], size)[:y.shape[0]]
            out.append(scales[k] * jnp.sqrt(jnp.mean(y * y)))
        return jnp.stack(out)

    def total(theta, idx_stage, idx_sample, args, spectra, scales, ref, limits, weight):
        v = values(theta, idx_stage, idx_sample, args, spectra, scales)
        excess = jnp.maximum(v[1:] / limits - 1.0, 0.0)
        return v[0] / ref + weight * jnp.sum(excess**2), v

    compiled = _COMPILED[key] = (jax.jit(jax.value_and_grad(total, has_aux=True)),
                                 jax.jit(values))
    return compiled


class _CurrentProblem:
    """The penalised objective of a current trajectory and its gradient (JAX, compiled)."""

    def __init__(self, spec, problem, terms, idx_stage, idx_sample, column, n_samples, ref,
                 limits, penalty):
        import jax
        import jax.numpy as jnp

        kinds = tuple(("reduce", t.reduction) if not t.quadratic else
                      ("filtered" if t.impulse is not None else "rms", None) for t in terms)
        self._grad, self._values = _objective(spec["graph"], spec["rows"], spec["solver"],
                                              column, kinds)
        self.ref = ref if ref > 0 else 1.0
        self.limits, self.penalty = limits, penalty
        with jax.enable_x64(True):
            size = 1 << (2 * n_samples - 1).bit_length()
            spectra = tuple(jnp.fft.rfft(jnp.asarray(t.impulse), size)
                            if t.impulse is not None else jnp.zeros(size // 2 + 1)
                            for t in terms)
            self.fixed = (jnp.asarray(idx_stage), jnp.asarray(idx_sample),
                          jax_arguments(problem), spectra,
                          jnp.asarray([t.scale for t in terms]))
            self.extra = (jnp.asarray(self.ref),
                          jnp.asarray(limits if limits.size else np.ones(0)),
                          jnp.asarray(penalty))

    def evaluate(self, theta):
        """``(objective, gradient, metric values)`` at currents ``theta`` (numpy)."""
        import jax

        with jax.enable_x64(True):
            (obj, vals), grad = self._grad(jax.numpy.asarray(theta), *self.fixed, *self.extra)
            return float(obj), np.asarray(grad, dtype=float), np.asarray(vals, dtype=float)

    def values(self, theta):
        """The metric and each constraint's value at ``theta``."""
        import jax

        with jax.enable_x64(True):
            return np.asarray(self._values(jax.numpy.asarray(theta), *self.fixed), dtype=float)

    def objective_of(self, vals):
        """The penalised objective of metric values."""
        limits = self.limits
        excess = np.maximum(vals[1:] / limits - 1.0, 0.0) if limits.size else np.zeros(0)
        return vals[0] / self.ref + self.penalty * float(np.sum(excess**2))

"""The active lower bound: the best any actuator force could do, solved exactly.

Put an actuator of unlimited force in place of the whole damper force (the
MR damper's ``F_MR``; the plant's basal damping ``c_s`` stays, but an
unlimited force can cancel or add to it, so nothing is lost). Every force a
semi-active damper can produce, whatever its controller, is one such force,
so the least value of a metric over all actuator forces, under the same
constraints, is a lower bound for every semi-active controller.

The force is held over each sample period and the metric taken at the
samples, so strictly the bound is over held forces: a semi-active force
varies within a period too, and the bound holds for it to the accuracy of
that discretisation (at the default ``dt`` of 1 ms, far below the gaps
between controllers).

On the linear plant (:func:`mrcontrol.passive_statespace`, ``F_MR`` as an
input) the response is the passive car's response to the road plus a
linear function of the force. With the force held over each sample period
(exact zero-order-hold discretisation) and a quadratic metric -- the RMS of
a signal, or of a linearly filtered one such as the Wk-weighted seat
acceleration ``a_w`` -- the squared metric is a quadratic form of the force
samples: :func:`active_bound` minimises it exactly, up to rounding, as a
finite-horizon LQ problem with a known disturbance (a backward Riccati
recursion over the plant's and the filter's states, then a forward pass).

Constraints (``{"suspension_travel": limit, "tyre_load_ratio": "passive"}``)
are RMS limits, quadratic as well: the problem stays convex and is solved
through its Lagrangian dual, a concave function of one multiplier per
constraint maximised by L-BFGS-B, each evaluation one Riccati pass. By
weak duality the reported value is a lower bound for any multipliers, and
it equals the constrained optimum at the dual optimum.

**Without a constraint the bound is 0** (to rounding): an ideal actuator
holds the body and seat still and lets the wheel follow the road, using as
much suspension travel as the road asks. A useful bound limits travel and
tyre load (:func:`mrcontrol.optimal_current` limits them to the levels of
the semi-active optimum itself).

Cost: a Riccati pass over an ``n``-sample problem (``n = duration /
sample_time``) takes a time linear in ``n`` and memory of ``n`` times the
state count (a gain and a state per sample).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal

from ..blocks.checks import mapping, positive
from ..engine.simulation import simulate
from ..loop.closedloop import closed_loop
from ..model.params import QuarterCarParams
from ..model.plant import passive_statespace
from ..roads.profiles import Road, check_road
from .objectives import objective_metric

__all__ = ["ActiveBound", "active_bound", "held_signal"]


class _Held(Road):
    """A signal held constant over each of consecutive periods (a zero-order hold)."""

    def __init__(self, values, period):
        self.values = np.asarray(values, dtype=float)
        self.period = period
        # the edges as the engine's time grid computes them (integer * period)
        self.edges = np.arange(self.values.size + 1) * period
        self.breakpoints = tuple(float(t) for t in self.edges[1:-1])
        self.max_step = math.inf

    def index(self, t):
        """Index of the period holding each time of ``t`` (a left limit stays in its period)."""
        k = np.searchsorted(self.edges, np.asarray(t, dtype=float), side="right") - 1
        return np.clip(k, 0, self.values.size - 1)

    def height(self, t):
        return self.values[self.index(t)]

    def __repr__(self):
        return f"held_signal(<{self.values.size} values>, period={self.period!r})"


def held_signal(values, period):
    """A signal (a :class:`~mrcontrol.Road`) held at ``values[k]`` over ``[k T, (k+1) T)``.

    Usable as a road or as any other input of :func:`mrcontrol.simulate`
    (``inputs={"i_cmd": held_signal(current, 1e-3)}``); the last value is
    held after the last period. Its breakpoints are the period edges.

    Parameters
    ----------
    values : array_like
        One finite value per period, 1-D, at least one.
    period : float
        Hold period ``T`` (s), > 0.

    Returns
    -------
    Road
    """
    from ..blocks.checks import real_array

    values = real_array(values, "values")
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"values must be a 1-D array of at least one value, got shape "
                         f"{values.shape}")
    return _Held(values, positive(period, "period"))


def check_constraints(constraints, argument="constraints"):
    """``{metric name: limit or "passive"}`` checked (limits finite and > 0)."""
    if constraints is None:
        return {}
    constraints = mapping(constraints, argument)
    checked = {}
    for key, limit in constraints.items():
        if not isinstance(key, str):
            raise TypeError(f"{argument} keys must be metric names, got {key!r}")
        if isinstance(limit, str):
            if limit != "passive":
                raise ValueError(f"{argument}[{key!r}] must be a limit > 0 or 'passive' (no "
                                 f"worse than the passive car), got {limit!r}")
            checked[key] = limit
        else:
            checked[key] = positive(limit, f"{argument}[{key!r}]")
    return checked


@dataclass
class ActiveBound:
    """The result of :func:`active_bound`.

    Attributes
    ----------
    value : float
        The lower bound on the metric (its unit).
    metric : str
        The metric's registry name.
    time : numpy.ndarray, shape (n,)
        Start of each hold period of the force (s).
    force : numpy.ndarray, shape (n,)
        The optimal actuator force (N, ``F_MR`` convention: positive pulls
        body and wheel together), in place of ``F_MR``.
    passive : float
        The metric of the passive car (``F_MR = 0``) on the same road.
    constraints : dict
        ``{name: {"limit": float, "value": float}}``: each limit and the
        value the optimal force reaches.
    multipliers : dict
        The dual multiplier of each constraint (0 where it is not active).
    road, duration, car, sample_time
        The problem.
    """

    value: float
    metric: str
    time: np.ndarray
    force: np.ndarray
    passive: float
    constraints: dict = field(default_factory=dict)
    multipliers: dict = field(default_factory=dict)
    road: object = None
    duration: float = None
    car: object = None
    sample_time: float = None

    def response(self):
        """The linear plant's response to the road and the optimal force (TimeResponseData)."""
        return simulate(passive_statespace(self.car), self.road, self.duration,
                        dt=self.sample_time,
                        inputs={"F_MR": held_signal(self.force, self.sample_time)})


def _zoh_plant(car, dt, signals):
    """Zero-order-hold model of the force's effect: ``(A, B, C)`` of ``signals``."""
    plant = passive_statespace(car)
    column = plant.input_labels.index("F_MR")
    rows = [plant.output_labels.index(s) for s in signals]
    direct = plant.D[rows, column]
    if np.any(direct != 0):
        bad = [s for s, d in zip(signals, direct) if d != 0]
        raise ValueError(f"metric: the active bound needs signals without a direct "
                         f"feedthrough of the damper force; {', '.join(bad)} have one (use "
                         "a_p, a displacement, a velocity, suspension_travel or tyre_force)")
    ns = plant.nstates
    block = np.zeros((ns + 1, ns + 1))
    block[:ns, :ns], block[:ns, ns] = plant.A, plant.B[:, column]
    exact = scipy.linalg.expm(block * dt)
    return exact[:ns, :ns], exact[:ns, ns], plant.C[rows]


def _sos_statespace(sos):
    """State-space ``(A, B, C, D)`` of a cascade of second-order sections (2 states each)."""
    a, b, c, d = np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0
    for section in sos:
        a2, b2, c2, d2 = scipy.signal.tf2ss(section[:3], section[3:])
        b2, c2, d2 = b2[:, 0], c2[0], float(d2[0, 0])
        n = a.shape[0]
        # this section after the cascade so far: its input is the cascade's output
        big = np.zeros((n + 2, n + 2))
        big[:n, :n], big[n:, :n], big[n:, n:] = a, np.outer(b2, c), a2
        a, b = big, np.concatenate([b, b2 * d])
        c, d = np.concatenate([d2 * c, c2]), d2 * d
    return a, b, c, d


class _Term:
    """One quadratic term: the mean square of ``b_k + c . z_k`` over the samples."""

    def __init__(self, metric, free, index):
        self.metric = metric
        self.b = metric.scale * metric.filtered(free)
        self.index = index              # the signal's row of the plant model
        self.passive = float(np.mean(self.b**2))


def _augmented(a_p, b_p, c_p, terms):
    """The plant and every term's filter as one state ``z``: ``(A, B, rows c_i)``."""
    rows = []
    ns = a_p.shape[0]
    size = ns + sum(2 * len(t.metric.sos) for t in terms if t.metric.sos is not None)
    a = np.zeros((size, size))
    a[:ns, :ns] = a_p
    b = np.zeros(size)
    b[:ns] = b_p
    offset = ns
    for t in terms:
        plant_row = np.zeros(size)
        plant_row[:ns] = c_p[t.index]
        if t.metric.sos is None:
            rows.append(t.metric.scale * plant_row)
            continue
        fa, fb, fc, fd = _sos_statespace(t.metric.sos)
        k = fa.shape[0]
        a[offset:offset + k, offset:offset + k] = fa
        a[offset:offset + k, :] += np.outer(fb, plant_row)
        row = fd * plant_row
        row[offset:offset + k] += fc
        rows.append(t.metric.scale * row)
        offset += k
    return a, b, np.array(rows)


def _solve(system, terms, weights):
    """The force sequence minimising ``sum_i w_i mean((b_i + c_i z)^2)``, by dynamic programming.

    A finite-horizon LQ problem with a known disturbance: a backward Riccati
    recursion of the cost-to-go ``z' P z + 2 p' z``, then the forward pass.
    Returns the force and each term's mean square.
    """
    a, b, rows = system
    w = np.asarray(weights, dtype=float)
    q = (rows.T * w) @ rows
    refs = np.array([t.b for t in terms])           # (n_terms, n + 1)
    lin = (rows.T * w) @ refs                       # (size, n + 1): the q_k
    n = refs.shape[1] - 1
    p_mat, p_vec = q.copy(), lin[:, n].copy()
    gains, feed = np.empty((n, a.shape[0])), np.empty(n)
    bb = float(b @ b)
    for k in range(n - 1, -1, -1):
        pb = p_mat @ b
        # a ridge at the rounding level of b' P b keeps a singular step solvable
        denom = float(b @ pb) + 1e-15 * bb * max(float(np.trace(p_mat)), 1e-300)
        gain = (pb @ a) / denom
        gains[k], feed[k] = gain, float(b @ p_vec) / denom
        p_mat = q + a.T @ (p_mat @ a) - np.outer(a.T @ pb, gain)
        p_mat = 0.5 * (p_mat + p_mat.T)
        p_vec = lin[:, k] + a.T @ p_vec - (a.T @ pb) * feed[k]
    z = np.zeros(a.shape[0])
    force = np.empty(n)
    states = np.empty((n + 1, a.shape[0]))
    states[0] = z
    for k in range(n):
        force[k] = -(gains[k] @ z + feed[k])
        z = a @ z + b * force[k]
        states[k + 1] = z
    errors = refs + rows @ states.T
    return force, np.mean(errors**2, axis=1)


def active_bound(road, duration, *, car=None, metric="a_w", sample_time=1e-3,
                 constraints=None):
    """The least value of a metric over all actuator forces: a bound for every semi-active car.

    Parameters
    ----------
    road : Road or callable
        The road, known in advance.
    duration : float
        Simulated time (s), a whole number of ``sample_time``.
    car : QuarterCarParams or dict, optional
        The car; the paper's by default.
    metric : str, optional
        A quadratic metric of the registry: ``"a_w"`` (default, Wk-weighted
        seat acceleration), ``"a_w:<signal>"``, ``"rms:<signal>"`` or
        ``"tyre_load_ratio"``, of a signal without direct feedthrough of
        the force (``a_p``, displacements, velocities,
        ``suspension_travel``, ``tyre_force``).
    sample_time : float, optional
        Hold period of the force and sample period of the metric (s),
        default 1 ms (``a_w`` needs 5 ms or less).
    constraints : dict, optional
        ``{metric: limit}`` RMS limits of quadratic metrics (same choice as
        ``metric``; ``"suspension_travel"`` is ``"rms:suspension_travel"``),
        a limit in the metric's unit or ``"passive"`` for the passive car's
        value on this road. ``None`` (default): no constraint, and the bound
        is 0 (see the module notes).

    Returns
    -------
    ActiveBound

    Raises
    ------
    ValueError
        If the metric or a constraint is not quadratic or not registered,
        ``sample_time`` does not divide ``duration``, or a limit is not > 0;
        the message names the argument.

    Examples
    --------
    ::

        from mrcontrol.analysis import active_bound
        bound = active_bound(mrcontrol.paper_step(), 4.0,
                             constraints={"suspension_travel": "passive",
                                          "tyre_load_ratio": "passive"})
        bound.value, bound.passive, bound.multipliers
    """
    road = check_road(road, "road")
    duration = positive(duration, "duration")
    sample_time = positive(sample_time, "sample_time")
    n = check_divides(duration, sample_time)
    car = QuarterCarParams.coerce(car, "car")
    constraints = check_constraints(constraints)
    metrics = [objective_metric(metric, sample_time, n + 1, car=car)]
    metrics += [objective_metric(k, sample_time, n + 1, car=car,
                                 argument=f"constraints[{k!r}]") for k in constraints]
    for k, m in zip(["metric", *constraints], metrics):
        if not m.quadratic:
            raise ValueError(f"{k}: {m.name!r} is not quadratic (an RMS of a linearly "
                             "filtered signal); the active bound needs one")
    signals = list(dict.fromkeys(m.signal for m in metrics))
    a_p, b_p, c_p = _zoh_plant(car, sample_time, signals)
    passive = simulate(closed_loop(None, car=car), road, duration, dt=sample_time)
    terms = [_Term(m, np.asarray(passive.outputs[m.signal], dtype=float),
                   signals.index(m.signal)) for m in metrics]
    system = _augmented(a_p, b_p, c_p, terms)
    limits = [t.passive if constraints[k] == "passive" else constraints[k] ** 2
              for k, t in zip(constraints, terms[1:])]
    for key, limit in zip(constraints, limits):
        if not limit > 0:
            raise ValueError(f"constraints[{key!r}]: the passive car's value on this road is 0 "
                             "(the road does not excite it within the duration); give a "
                             "positive limit or a longer duration")
    norm = terms[0].passive if terms[0].passive > 0 else 1.0

    def dual(mu):
        force, values = _solve(system, terms, [1.0 / norm, *(m / c for m, c in
                                                                zip(mu, limits))])
        slack = np.array([v / c - 1.0 for v, c in zip(values[1:], limits)])
        return values[0] / norm + float(np.dot(mu, slack)), slack, force, values

    if limits:
        # (both the objective and the constraints are normalised to about 1: their
        # multipliers are typically 1e-3 to 1e-1, and starting there halves the passes)
        result = scipy.optimize.minimize(
            lambda mu: tuple(-np.asarray(v) for v in dual(mu)[:2]), np.full(len(limits), 0.01),
            jac=True, method="L-BFGS-B", bounds=[(0.0, None)] * len(limits),
            options={"ftol": 1e-10, "gtol": 1e-7, "maxiter": 200})
        mu = np.asarray(result.x)
    else:
        mu = np.zeros(0)
    lower, _, force, values = dual(mu)
    return ActiveBound(
        value=float(math.sqrt(max(lower * norm, 0.0))), metric=metrics[0].name,
        time=np.arange(n) * sample_time, force=force,
        passive=float(math.sqrt(terms[0].passive)),
        constraints={k: {"limit": float(math.sqrt(c)), "value": float(math.sqrt(v))}
                     for k, c, v in zip(constraints, limits, values[1:])},
        multipliers={k: float(m) for k, m in zip(constraints, mu)},
        road=road, duration=duration, car=car, sample_time=sample_time)


def check_divides(duration, period, argument="sample_time"):
    """The whole number ``duration / period``, or a ``ValueError`` naming ``argument``."""
    ratio = duration / period
    count = int(round(ratio))
    if count < 1 or abs(ratio - count) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"{argument} ({period!r} s) must divide the duration ({duration!r} s) "
                         f"into a whole number of periods, got {ratio:.6g}")
    return count

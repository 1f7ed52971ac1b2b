"""Fast batched simulation of many closed-loop scenarios at once.

:func:`simulate_batch` runs the *same blocks* that :func:`mrcontrol.closed_loop`
wires -- their own update and output functions, which broadcast over a
trailing batch axis -- in the data-path order of
:class:`mrcontrol.LoopBlocks`, with a fixed-step classical Runge-Kutta
scheme on a state of shape ``(n_states, N)``. One call simulates ``N``
scenarios (roads, parameter values per column) for the price of a few numpy
operations per stage, instead of one python-control simulation each.

It is meant for sweeps and tuning. Its fixed step (default 0.5 ms) is
aligned with the road's breakpoints; results agree with
:func:`mrcontrol.simulate` to the accuracy the tests state, and final
claims should be checked with :func:`mrcontrol.simulate`.
"""

from __future__ import annotations

import math

import numpy as np

from .closedloop import DEFAULT_SENSOR_BANDWIDTH, loop_blocks
from .plant import OUTPUT_NAMES
from .roads import check_road

__all__ = ["simulate_batch", "BatchResponse"]

_SIGNALS = (*OUTPUT_NAMES, "F_MR", "i")


class BatchResponse:
    """Sampled outputs of a batch of closed-loop simulations.

    Attributes
    ----------
    time : numpy.ndarray, shape (n_samples,)
        Sample times (s).
    outputs : dict of numpy.ndarray, shape (N, n_samples)
        Every plant output, ``F_MR`` and ``i`` by name.
    """

    def __init__(self, time, outputs):
        self.time = time
        self.outputs = outputs

    def __getitem__(self, name):
        if name not in self.outputs:
            raise ValueError(
                f"unknown signal {name!r}; available signals are {', '.join(self.outputs)}")
        return self.outputs[name]

    @property
    def size(self):
        """Number of scenarios ``N``."""
        return next(iter(self.outputs.values())).shape[0]

    def rms(self, name):
        """RMS of a signal over the samples, per scenario (shape ``(N,)``)."""
        return np.sqrt(np.mean(self[name] ** 2, axis=1))

    def peak(self, name):
        """Largest absolute value of a signal, per scenario (shape ``(N,)``)."""
        return np.max(np.abs(self[name]), axis=1)


class _FusedLoop:
    """The closed loop's right-hand side, evaluated block by block on batches."""

    def __init__(self, blocks, params):
        self.blocks = blocks
        self.order = [(key, getattr(blocks, key)) for key in
                      ("plant", "sensors", "controller", "inverse", "driver", "damper")]
        self.params = {}
        for _, block in self.order:
            if block is not None:
                self.params.update(block.params)
        self.params.update(params or {})
        self.slices, start = {}, 0
        for key, block in self.order:
            n = 0 if block is None else block.nstates
            self.slices[key] = slice(start, start + n)
            start += n
        self.nstates = start

    def _out(self, key, t, x, u):
        block = getattr(self.blocks, key)
        return np.asarray(block.outfcn(t, x[self.slices[key]], u, self.params), dtype=float)

    def _upd(self, key, t, x, u):
        block = getattr(self.blocks, key)
        if block.nstates == 0:
            return None
        return np.asarray(block.updfcn(t, x[self.slices[key]], u, self.params), dtype=float)

    @staticmethod
    def _inputs(block, signals, n):
        """Input array of a block, ordered by its own input labels."""
        if not block.input_labels:
            return np.zeros((0, n))
        return np.stack([np.broadcast_to(signals[name], (n,)) for name in block.input_labels])

    def evaluate(self, t, x, road):
        """State derivative and the recorded signals at one stage."""
        b, n = self.blocks, x.shape[1]
        zero = np.zeros(n)
        plant_x = x[self.slices["plant"]]
        derivatives = {}
        if b.controller is None:
            force, current = zero, zero
        else:
            # Plant outputs without feedthrough do not depend on F_MR.
            signals = {"x_r": road, "F_MR": zero}
            free = dict(zip(OUTPUT_NAMES, b.plant.outfcn(
                t, plant_x, self._inputs(b.plant, signals, n), self.params)))
            signals.update(free)
            measured = dict(free)
            if b.sensors is not None:
                measured.update(zip(b.sensors.output_labels,
                                    self._out("sensors", t, x, np.zeros((0, n)))))
            u_c = self._inputs(b.controller, measured, n)
            command = self._out("controller", t, x, u_c)
            derivatives["controller"] = self._upd("controller", t, x, u_c)
            signals[b.controller.output_labels[0]] = command[0]
            if b.inverse is not None:
                u_inv = self._inputs(b.inverse, signals, n)
                derivatives["inverse"] = self._upd("inverse", t, x, u_inv)
                signals["i_cmd"] = self._out("inverse", t, x, u_inv)[0]
            u_drv = self._inputs(b.driver, signals, n)
            derivatives["driver"] = self._upd("driver", t, x, u_drv)
            current = signals["i"] = self._out("driver", t, x, u_drv)[0]
            u_d = self._inputs(b.damper, signals, n)
            derivatives["damper"] = self._upd("damper", t, x, u_d)
            force = self._out("damper", t, x, u_d)[0]
        u_plant = self._inputs(b.plant, {"x_r": road, "F_MR": force}, n)
        derivatives["plant"] = b.plant.updfcn(t, plant_x, u_plant, self.params)
        outputs = np.asarray(b.plant.outfcn(t, plant_x, u_plant, self.params))
        if b.sensors is not None:
            sensed = dict(zip(OUTPUT_NAMES, outputs), F_MR=force)
            u_s = self._inputs(b.sensors, sensed, n)
            derivatives["sensors"] = self._upd("sensors", t, x, u_s)
        dx = np.empty_like(x)
        for key, _ in self.order:
            if self.slices[key].stop > self.slices[key].start:
                dx[self.slices[key]] = derivatives[key]
        return dx, np.vstack([outputs, force, current])


def _road_matrix(roads, n):
    if callable(roads) or not isinstance(roads, (list, tuple)):
        roads = [check_road(roads)] * n
    roads = [check_road(r, argument=f"roads[{k}]") for k, r in enumerate(roads)]
    if len(roads) != n:
        raise ValueError(f"roads must be one road or {n} roads, got {len(roads)}")
    return roads


def simulate_batch(controller, roads, duration, *, n=None, params=None, damper=None,
                   block_params=None, dt=1e-3, step=5e-4, **loop_options):
    """Simulate ``N`` closed-loop scenarios at once with fixed-step RK4.

    Parameters
    ----------
    controller : control.NonlinearIOSystem or None
        Controller block (``None``: the passive car without MR damper).
    roads : Road or list of Road
        One road for every scenario, or one road per scenario.
    duration : float
        Simulated time (s), > 0.
    n : int, optional
        Number of scenarios when ``roads`` is a single road and no
        ``block_params`` array sets it; default 1.
    params : QuarterCarParams, optional
        Plant parameters (shared by all scenarios).
    damper : optional
        Damper block or model, as for :func:`mrcontrol.closed_loop`.
    block_params : dict, optional
        python-control parameter values by key (e.g.
        ``{"controller_c_sky": np.linspace(500, 5000, 50)}``): scalars, or
        arrays of shape ``(N,)`` giving one value per scenario.
    dt : float, optional
        Output sample period (s), a multiple of ``step``; default 1 ms.
    step : float, optional
        Integration step (s), default 0.5 ms. It must resolve the fastest
        block dynamics (the damper's branch filter, 1 ms by default, and the
        100 Hz sensor filters); RK4 is stable up to 2.8 time constants.
    **loop_options
        Passed to :func:`mrcontrol.loop_blocks` (``i_max``,
        ``sensor_bandwidth``, ...).

    Returns
    -------
    BatchResponse
        Outputs of shape ``(N, n_samples)``, samples at ``0, dt, ...``.

    Raises
    ------
    ValueError
        If an argument is out of range, a road is not finite, or the
        response is not finite.
    """
    for value, name in ((duration, "duration"), (dt, "dt"), (step, "step")):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    ratio = dt / step
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"dt ({dt}) must be a multiple of step ({step})")
    ratio = int(round(ratio))
    block_params = dict(block_params or {})
    sizes = {np.size(v) for v in block_params.values() if np.ndim(v) > 0}
    if len(sizes) > 1:
        raise ValueError(f"block_params arrays must all have the same length, got {sizes}")
    if n is None:
        n = sizes.pop() if sizes else (len(roads) if isinstance(roads, (list, tuple)) else 1)
    roads = _road_matrix(roads, n)
    loop_options.setdefault("sensor_bandwidth", DEFAULT_SENSOR_BANDWIDTH)
    blocks = loop_blocks(controller, damper, params, **loop_options)
    unknown = [k for k in block_params
               if not any(b is not None and k in b.params for b in
                          (blocks.plant, blocks.controller, blocks.inverse, blocks.driver,
                           blocks.damper, blocks.sensors))]
    if unknown:
        raise ValueError(f"block_params: unknown parameter(s) {unknown}")
    fused = _FusedLoop(blocks, block_params)

    n_steps = int(math.floor(duration / step + 1e-9))
    n_samples = n_steps // ratio + 1
    breaks = sorted({b for r in roads for b in r.breakpoints if 0 < b < duration})

    unique = list({id(r): r for r in roads}.values())
    column = np.array([[id(u) for u in unique].index(id(r)) for r in roads])

    def road_at(t, left=False):
        tt = np.nextafter(t, -np.inf) if left else t
        values = np.array([r(tt) for r in unique], dtype=float)[column]
        if not np.all(np.isfinite(values)):
            raise ValueError(f"a road returned a non-finite value at t = {t:.6g} s")
        return values

    x = np.zeros((fused.nstates, n))
    record = np.empty((len(_SIGNALS), n, n_samples))
    _, y = fused.evaluate(0.0, x, road_at(0.0))
    record[:, :, 0] = y
    t = 0.0
    for k in range(1, n_steps + 1):
        t_end = k * step
        # Split a step at a road breakpoint so that no jump falls inside it.
        stops = [b for b in breaks if t < b < t_end - 1e-12] + [t_end]
        for stop in stops:
            h = stop - t
            r0, r_mid, r1 = road_at(t), road_at(t + h / 2), road_at(stop, left=True)
            k1, _ = fused.evaluate(t, x, r0)
            k2, _ = fused.evaluate(t + h / 2, x + h / 2 * k1, r_mid)
            k3, _ = fused.evaluate(t + h / 2, x + h / 2 * k2, r_mid)
            k4, _ = fused.evaluate(stop, x + h * k3, r1)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t = stop
        t = t_end
        if k % ratio == 0:
            _, y = fused.evaluate(t, x, road_at(t))
            record[:, :, k // ratio] = y
    if not np.all(np.isfinite(record)):
        raise ValueError("the batched response is not finite; reduce step")
    time = np.arange(n_samples) * dt
    return BatchResponse(time, dict(zip(_SIGNALS, record)))


"""Hysteresis loops of damper models under harmonic motion, and their figures."""

from collections import namedtuple

import control as ct
import numpy as np

from ..blocks.checks import integer, positive, real, real_array, sequence
from .blocks import mr_damper
from .boucwen import BOUC_WEN_SOLVER_SETTINGS, SpencerBoucWen

__all__ = ["HysteresisLoop", "hysteresis_loop", "dissipated_energy", "plot_hysteresis"]

class HysteresisLoop(namedtuple("HysteresisLoop", "time displacement velocity force")):
    """One steady cycle of a harmonic test (a named tuple of arrays).

    Parameters
    ----------
    time, displacement, velocity, force : array_like
        Time (s), piston displacement (m), velocity (m/s) and damper force
        (N): finite 1-D arrays of one length.

    Raises
    ------
    TypeError
        If a field is not an array of real numbers.
    ValueError
        If a field is not finite, not 1-D or of another length.
    """

    __slots__ = ()

    def __new__(cls, time, displacement, velocity, force):
        arrays = [real_array(value, name) for value, name in
                  zip((time, displacement, velocity, force), cls._fields)]
        if any(a.ndim != 1 or a.shape != arrays[0].shape for a in arrays):
            raise ValueError("time, displacement, velocity and force must be 1-D arrays of "
                             f"one length, got shapes {[a.shape for a in arrays]}")
        return super().__new__(cls, *arrays)


def _block_and_solver(model):
    if isinstance(model, ct.NonlinearIOSystem):
        block = model
        stiff = "u" in block.state_labels  # the Bouc-Wen block
    else:
        block = mr_damper(model)
        stiff = isinstance(model, SpencerBoucWen)
    for s in ("v_rel", "i"):
        if s not in block.input_labels:
            raise ValueError(f"model: the damper block must have an input {s!r}")
    if "F_MR" not in block.output_labels:
        raise ValueError("model: the damper block must have an output 'F_MR'")
    return block, (dict(BOUC_WEN_SOLVER_SETTINGS) if stiff else {})


def hysteresis_loop(model, amplitude=0.005, frequency=5.0, current=0.0, *, cycles=3,
                    points_per_cycle=400):
    """Simulate ``x = amplitude sin(2 pi f t)`` and return the last cycle.

    Parameters
    ----------
    model : ChoiPolynomialDamper, SpencerBoucWen or control.NonlinearIOSystem
        A damper model, or a damper block (inputs ``v_rel``, ``i``, output
        ``F_MR``) started from a zero state.
    amplitude : float, optional
        Displacement amplitude in m, default 5 mm (the paper's Fig. 1 test).
    frequency : float, optional
        Frequency in Hz, default 5 Hz.
    current : float, optional
        Constant coil current in A.
    cycles : int, optional
        Cycles simulated (>= 2); all but the last settle the states.
    points_per_cycle : int, optional
        Samples per cycle of the returned loop; also bounds the solver step.

    Returns
    -------
    HysteresisLoop
        ``time, displacement, velocity, force`` of the last cycle, closed
        (first and last sample one period apart).
    """
    amplitude = positive(amplitude, "amplitude")
    frequency = positive(frequency, "frequency")
    current = real(current, "current")
    cycles = integer(cycles, "cycles", low=2, high=1000)
    points_per_cycle = integer(points_per_cycle, "points_per_cycle", low=50, high=100_000)
    block, settings = _block_and_solver(model)
    omega = 2.0 * np.pi * frequency
    n = int(cycles) * int(points_per_cycle)
    t = np.linspace(0.0, int(cycles) / frequency, n + 1)
    v = amplitude * omega * np.cos(omega * t)
    u = np.zeros((block.ninputs, t.size))
    u[block.input_labels.index("v_rel")] = v
    u[block.input_labels.index("i")] = current
    kwargs = dict(settings.get("solve_ivp_kwargs", {}))
    kwargs["max_step"] = 1.0 / frequency / points_per_cycle
    resp = ct.input_output_response(
        block, t, u, np.zeros(block.nstates),
        solve_ivp_method=settings.get("solve_ivp_method", "RK45"), solve_ivp_kwargs=kwargs)
    force = np.asarray(np.atleast_2d(resp.outputs)[block.output_labels.index("F_MR")])
    last = slice(n - int(points_per_cycle), n + 1)
    return HysteresisLoop(t[last], amplitude * np.sin(omega * t[last]), v[last], force[last])


def dissipated_energy(model, amplitude=0.005, frequency=5.0, current=0.0, **kwargs):
    """Energy in J dissipated per steady cycle, the loop area ``int F dx``.

    Parameters
    ----------
    model, amplitude, frequency, current
        As in :func:`hysteresis_loop`; ``kwargs`` are passed on to it.

    Returns
    -------
    float
        ``int F v dt`` over one cycle (trapezoidal rule); positive for a
        dissipative damper.
    """
    loop = hysteresis_loop(model, amplitude, frequency, current, **kwargs)
    return float(np.trapezoid(loop.force * loop.velocity, loop.time))


def plot_hysteresis(model, amplitude=0.005, frequency=5.0, currents=(0.0, 0.5, 1.0, 2.0),
                    *, axes=None, **kwargs):
    """Plot force against displacement and against velocity for several currents.

    Parameters
    ----------
    model : ChoiPolynomialDamper, SpencerBoucWen or control.NonlinearIOSystem
        As in :func:`hysteresis_loop`.
    amplitude : float, optional
        Displacement amplitude in m, default 5 mm.
    frequency : float, optional
        Frequency in Hz, default 5 Hz (the paper's Fig. 1 test).
    currents : sequence of float, optional
        Currents in A, one loop each.
    axes : pair of matplotlib Axes, optional
        Where to draw; default a new figure with two axes, constrained
        layout and the legend right of them.
    **kwargs
        Passed to :func:`hysteresis_loop`.

    Returns
    -------
    control.ControlPlot
        ``axes`` of shape ``(1, 2)``: force (N) against displacement (mm)
        and against velocity (mm/s); ``lines[0, k]`` the list of loops of
        axes ``k``, one per current; ``figure`` and ``legend``. (Earlier
        versions returned ``(figure, axes)``: ``fig, axes =
        plot_hysteresis(...)`` becomes ``cplt = plot_hysteresis(...)``,
        ``cplt.figure``, ``cplt.axes[0]``.)
    """
    import matplotlib.pyplot as plt
    from matplotlib.axes import Axes

    _block_and_solver(model)                 # the model is checked before any figure
    currents = [real(c, "currents") for c in sequence(currents, "currents")]
    made_here = axes is None
    if made_here:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained", squeeze=False)
    else:
        axes = np.array(sequence(axes, "axes"), dtype=object).reshape(1, -1)
        if axes.size != 2 or not all(isinstance(ax, Axes) for ax in axes.flat):
            raise TypeError(f"axes must be a pair of matplotlib Axes, got {axes!r}")
        fig = axes[0, 0].figure
    ax_x, ax_v = axes[0]
    lines = np.empty((1, 2), dtype=object)
    lines[0, 0], lines[0, 1] = [], []
    for current in currents:
        loop = hysteresis_loop(model, amplitude, frequency, current, **kwargs)
        label = f"{current:g} A"
        lines[0, 0] += ax_x.plot(1e3 * loop.displacement, loop.force, label=label)
        lines[0, 1] += ax_v.plot(1e3 * loop.velocity, loop.force, label=label)
    ax_x.set_xlabel("displacement (mm)")
    ax_v.set_xlabel("velocity (mm/s)")
    for ax in axes.flat:
        ax.set_ylabel("damper force F_MR (N)")
        ax.grid(True)
    handles, labels = ax_v.get_legend_handles_labels()
    if made_here:
        legend = fig.legend(handles, labels, title="current", loc="outside right upper")
    else:
        legend = ax_v.legend(handles, labels, title="current", loc="upper left",
                             bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle(f"{type(model).__name__}: {frequency:g} Hz, +/-{1e3 * amplitude:g} mm")
    return ct.ControlPlot(lines, axes, fig, legend=legend)

"""Is the fixed step fine enough? Simulate at ``step`` and ``step / 2`` and compare.

A smooth loop converges with the scheme's order (RK4: the difference falls
16-fold per halving), so the two runs agree to far below the signals'
size. A loop whose right-hand side switches faster than the step -- a
controller that chatters, a relay -- does not: its RMS values may still
agree while its pointwise signals (a damper force) differ by their whole
swing. :func:`step_convergence` measures both, per output.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..blocks.checks import positive
from .prepare import default_step
from .simulation import simulate

__all__ = ["step_convergence", "StepConvergence"]

#: The result of :func:`step_convergence`; every per-output field is a dict keyed by output.
StepConvergence = namedtuple("StepConvergence", [
    "step", "engine", "outputs", "max_difference", "scale", "relative", "rms_difference",
    "peak_difference", "flagged", "converged"])
StepConvergence.__doc__ = """Two runs of one loop, at ``step`` and ``step / 2``, compared.

Attributes
----------
step : float
    The coarser step (s); the finer is half of it.
engine : str
    The engine both ran on.
outputs : tuple of str
    The outputs compared.
max_difference : dict
    ``{output: max |y(step) - y(step / 2)|}`` over the output samples, in the
    output's unit.
scale : dict
    ``{output: max |y(step / 2)|}``, the size the difference is measured against.
relative : dict
    ``{output: max_difference / scale}`` (0 for an output that stays 0).
rms_difference, peak_difference : dict
    ``{output: |RMS(step) - RMS(step / 2)|}`` and the same of the peaks
    ``max |y|``, in the output's unit.
flagged : tuple of str
    The outputs whose ``relative`` difference is above ``rtol``.
converged : bool
    ``True`` when no output is flagged.
"""


def step_convergence(system, road, duration, *, step=None, rtol=0.01, outputs=None,
                     engine="numpy", dt=1e-3, **options):
    """Simulate at ``step`` and at ``step / 2`` and report how far the outputs moved.

    Parameters
    ----------
    system : control.NonlinearIOSystem
        The loop, as for :func:`mrcontrol.simulate`.
    road : Road or callable
        Road profile (m).
    duration : float
        Simulated time (s), > 0.
    step : float, optional
        The step to check (s), > 0; by default the step :func:`mrcontrol.simulate`
        would take (``mrcontrol.config.defaults["engine.step"]`` or the finer
        step a block declares, dividing ``dt``). ``dt`` must be a multiple of it.
    rtol : float, optional
        An output is flagged when its largest pointwise difference exceeds
        ``rtol`` times its largest magnitude; default 0.01 (1 %), > 0.
    outputs : sequence of str, optional
        Outputs to compare; all by default.
    engine : {"numpy", "jax"}, optional
        A fixed-step engine; default ``"numpy"``.
    dt : float, optional
        Output sample period (s), default 1 ms; both runs are compared there.
    **options
        Further keywords of :func:`mrcontrol.simulate` (``params``,
        ``inputs``, ``x0``, ``road_input``, ``solver``).

    Returns
    -------
    StepConvergence
        Per output: the largest pointwise difference, its size relative to
        the output, the differences of the RMS values and of the peaks, and
        which outputs are flagged.

    Raises
    ------
    ValueError
        If ``engine`` is not a fixed-step engine, ``rtol`` or ``step`` is not
        positive and finite, an output is unknown, or any argument of
        :func:`mrcontrol.simulate` is out of range.

    Notes
    -----
    Costs two simulations, the second with twice the steps: about three
    times one run at ``step``. For an explicit scheme of order ``p`` on a
    smooth loop the difference estimates the error at ``step`` to within a
    factor ``2**p / (2**p - 1)`` (RK4: 16/15).

    Examples
    --------
    >>> import mrcontrol
    >>> check = mrcontrol.engine.step_convergence(
    ...     mrcontrol.quarter_car(), mrcontrol.step(0.05, 0.02), 0.1)
    >>> check.converged
    True
    """
    if engine not in ("numpy", "jax"):
        raise ValueError(f"engine must be 'numpy' or 'jax' (a fixed-step engine: the "
                         f"python-control engine chooses its own steps), got {engine!r}")
    rtol = positive(rtol, "rtol")
    dt = positive(dt, "dt")
    step = default_step(system, dt) if step is None else positive(step, "step")
    coarse = simulate(system, road, duration, engine=engine, step=step, dt=dt, **options)
    fine = simulate(system, road, duration, engine=engine, step=step / 2, dt=dt, **options)
    names = tuple(coarse.output_labels)
    if outputs is not None:
        from ..model.signals import check_signal_names

        names = tuple(check_signal_names(outputs, names, "outputs"))
        if not names:
            raise ValueError("outputs is empty; name at least one output, or pass None for "
                             "all of them")
    fields = {key: {} for key in ("max_difference", "scale", "relative", "rms_difference",
                                  "peak_difference")}
    for name in names:
        a, b = np.asarray(coarse.outputs[name]), np.asarray(fine.outputs[name])
        difference, scale = float(np.max(np.abs(a - b))), float(np.max(np.abs(b)))
        fields["max_difference"][name] = difference
        fields["scale"][name] = scale
        fields["relative"][name] = difference / scale if scale > 0 else 0.0
        fields["rms_difference"][name] = abs(float(np.sqrt(np.mean(a**2)))
                                             - float(np.sqrt(np.mean(b**2))))
        fields["peak_difference"][name] = abs(float(np.max(np.abs(a))) - scale)
    flagged = tuple(n for n in names if fields["relative"][n] > rtol)
    return StepConvergence(step=step, engine=coarse.engine, outputs=names, flagged=flagged,
                           converged=not flagged, **fields)

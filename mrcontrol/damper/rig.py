"""A virtual damper test rig, and measured test reports read into the same shape.

:func:`test_rig` drives a damper model (any
:class:`~mrcontrol.damper.DamperModel`) with the displacement-controlled
tests of a damper characterisation: every combination of amplitude,
frequency and current, as a sine, a triangle (constant-velocity strokes) or
band-limited random displacement. The model's internal state (the Bouc-Wen
``z``, a coil filter, a branch filter...) is integrated along the prescribed
motion by LSODA at tight tolerances (rtol 1e-8), restarted at every velocity
reversal of a triangle, so that the rig can serve as the reference of an
identification. :func:`read_test_data` reads a measured report of the same
shape from CSV or Parquet, mapping column names and units to SI.

Both return a tidy :class:`pandas.DataFrame`, one row per sample, with the
columns of :data:`TEST_COLUMNS`: ``test`` (an id), the test's conditions
``waveform``, ``amplitude`` (m), ``frequency`` (Hz), and the time series
``time`` (s), ``displacement`` (m), ``velocity`` (m/s), ``current`` (A),
``force`` (N). pandas is an optional dependency (``pip install
mrcontrol[pandas]``), imported when these functions run.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..blocks.checks import (
    choice,
    file_path,
    integer,
    mapping,
    positive,
    real,
    real_array,
    sequence,
)
from .model import as_damper_model

__all__ = ["TEST_COLUMNS", "WAVEFORMS", "UNITS", "test_rig", "read_test_data"]

#: Columns of a test-data frame, in order.
TEST_COLUMNS = ("test", "waveform", "amplitude", "frequency", "time", "displacement",
                "velocity", "current", "force")

#: Waveforms of :func:`test_rig`.
WAVEFORMS = ("sine", "triangle", "random")

#: Units :func:`read_test_data` converts, by quantity: unit name -> factor to SI.
UNITS = {
    "time": {"s": 1.0, "ms": 1e-3},
    "displacement": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "in": 0.0254},
    "velocity": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "in/s": 0.0254},
    "force": {"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605},
    "current": {"A": 1.0, "mA": 1e-3},
}
UNITS["amplitude"] = UNITS["displacement"]
UNITS["frequency"] = {"Hz": 1.0}

_REQUIRED = ("time", "displacement", "velocity", "current", "force")


# -- prescribed motions -------------------------------------------------------
def _sine(amplitude, frequency, cycles, rng):
    """``a r(t) sin(w t)``: ``cycles`` steady periods after one ramp-in period ``r``."""
    w, period = 2.0 * np.pi * frequency, 1.0 / frequency

    def ramp(t):
        t = np.asarray(t, dtype=float)
        inside = t < period
        r = np.where(inside, 0.5 * (1.0 - np.cos(np.pi * t / period)), 1.0)
        dr = np.where(inside, 0.5 * np.pi / period * np.sin(np.pi * t / period), 0.0)
        return r, dr

    def x(t):
        return amplitude * ramp(t)[0] * np.sin(w * t)

    def v(t):
        r, dr = ramp(t)
        return amplitude * (dr * np.sin(w * t) + r * w * np.cos(w * t))

    return x, v, (cycles + 1.0) * period, [period]


def _triangle(amplitude, frequency, cycles, rng):
    speed = 4.0 * amplitude * frequency
    period = 1.0 / frequency

    def x(t):
        phase = np.mod(np.asarray(t) / period + 0.25, 1.0)   # 0.25 at t = 0: x = 0, rising
        return amplitude * (4.0 * np.abs(phase - 0.5) - 1.0) * -1.0

    def v(t):
        phase = np.mod(np.asarray(t) / period + 0.25, 1.0)
        return speed * np.where(phase < 0.5, 1.0, -1.0)

    duration = cycles * period
    reversals = [(0.25 + 0.5 * k) * period for k in range(2 * int(np.ceil(cycles)) + 1)]
    return x, v, duration, [r for r in reversals if 0.0 < r < duration]


def _random(amplitude, frequency, cycles, rng):
    """Flat displacement spectrum from frequency / 10 to frequency, random phases.

    Duration ``10 cycles / frequency`` (``cycles`` periods of the lowest
    component), a half-cosine ramp over the first tenth (start from rest),
    scaled to a peak displacement of ``amplitude``.
    """
    duration = 10.0 * cycles / frequency
    df = 1.0 / duration
    f = np.arange(np.ceil(0.1 * frequency / df), np.floor(frequency / df) + 1) * df
    w = 2.0 * np.pi * f[:, None]
    phase = rng.uniform(0.0, 2.0 * np.pi, f.size)[:, None]
    ramp_t = 0.1 * duration

    def raw(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = np.sin(w * t + phase).sum(axis=0)
        ds = (w * np.cos(w * t + phase)).sum(axis=0)
        r = np.where(t < ramp_t, 0.5 * (1.0 - np.cos(np.pi * t / ramp_t)), 1.0)
        dr = np.where(t < ramp_t, 0.5 * np.pi / ramp_t * np.sin(np.pi * t / ramp_t), 0.0)
        return r * s, dr * s + r * ds

    grid = np.linspace(0.0, duration, 20001)
    scale = amplitude / np.max(np.abs(raw(grid)[0]))
    return (lambda t: scale * raw(t)[0].reshape(np.shape(t)),
            lambda t: scale * raw(t)[1].reshape(np.shape(t)), duration, [])


_MOTIONS = {"sine": _sine, "triangle": _triangle, "random": _random}


def _integrate(model, position, velocity, amplitudes, currents, times, breaks):
    """Forces ``(G, T)`` of G tests sharing a unit motion, from rest (LSODA, rtol 1e-8).

    Test ``g`` moves as ``amplitudes[g] * position(t)`` at ``amplitudes[g] *
    velocity(t)`` with the current ``currents[g]`` (a state named ``x``, the
    piston displacement by the models' convention, is the prescribed one);
    their states are integrated together, with the Jacobian's diagonal
    blocks by finite differences (one test does not act on another).
    """
    from scipy.integrate import solve_ivp

    n, g = len(model.state_names), amplitudes.size
    states = np.zeros((n, g, times.size))
    scale = 1e-9 * np.maximum(1.0, np.abs(amplitudes))
    if n:
        edges = [0.0, *breaks, times[-1]]
        state = np.zeros(n * g)
        for start, stop in zip(edges[:-1], edges[1:]):
            inside = (times >= start) & (times <= stop)
            t_eval = np.unique(np.r_[times[inside], stop])
            margin = 1e-9 * (stop - start)

            def derivative(t, s, lo=start + margin, hi=stop - margin):
                # the velocity of this segment only (a triangle reverses at its ends)
                v = amplitudes * float(velocity(min(max(t, lo), hi)))
                return np.asarray(model.derivative_xp(s.reshape(n, g), v, currents),
                                  dtype=float)

            def rhs(t, s):
                return derivative(t, s).ravel()

            def jac(t, s):
                base, blocks = derivative(t, s), np.zeros((n, n, g))
                for j in range(n):
                    step = np.zeros((n, g))
                    step[j] = scale * np.maximum(1.0, np.abs(s.reshape(n, g)[j]) * 1e3)
                    blocks[:, j] = (derivative(t, s + step.ravel()) - base) / step[j]
                full = np.zeros((n, g, n, g))
                idx = np.arange(g)
                full[:, idx, :, idx] = np.moveaxis(blocks, 2, 0)
                return full.reshape(n * g, n * g)

            sol = solve_ivp(rhs, (start, stop), state, method="LSODA", t_eval=t_eval,
                            jac=jac, rtol=1e-8, atol=1e-12, first_step=1e-6)
            if not sol.success:
                raise RuntimeError(f"the rig's integration failed: {sol.message}")
            states[:, :, inside] = sol.y.reshape(n, g, -1)[:, :, np.searchsorted(
                t_eval, times[inside])]
            state = sol.y[:, -1]
    if "x" in model.state_names:            # the piston displacement: the prescribed one
        states[list(model.state_names).index("x")] = amplitudes[:, None] * position(times)
    v = amplitudes[:, None] * velocity(times)[None, :]
    with np.errstate(all="ignore"):
        force = np.asarray(model.force_xp(states, v, currents[:, None]), dtype=float)
    if not np.all(np.isfinite(force)):
        raise ValueError(f"the force of {type(model).__name__} is not finite in these tests")
    return force * np.ones((g, times.size))


def test_rig(model, *, amplitudes, frequencies, currents, cycles=3, sample_rate=1000.0,
             waveform="sine", noise=0.0, seed=0):
    """Displacement-controlled tests of a damper model, as a tidy data frame.

    Each combination of amplitude, frequency and current is one test,
    starting from rest (every state zero) at ``x = 0``; a sine is ramped in
    over one extra period first (a rig cannot start at full velocity, nor
    can a stiff model's replay follow such a start). The model's state is
    integrated along the prescribed motion (LSODA, rtol 1e-8, atol 1e-12,
    restarted at a triangle's reversals), so the forces are accurate to
    about 1e-6 of their size: a reference for identification.

    Parameters
    ----------
    model : DamperModel
        The damper (a :class:`~mrcontrol.damper.DamperModel` instance).
    amplitudes : sequence of float
        Displacement amplitudes in m (> 0): the peak of the motion.
    frequencies : sequence of float
        Test frequencies in Hz (> 0); for ``"random"`` the upper edge of
        the band.
    currents : sequence of float
        Coil currents in A, within [0, model.i_max], held through a test.
    cycles : float, optional
        Periods per test (default 3; a sine has one more, the ramp-in); for
        ``"random"`` the test lasts
        ``10 cycles / frequency``.
    sample_rate : float, optional
        Samples per second (Hz), default 1000; at least 20 per period.
    waveform : {"sine", "triangle", "random"}, optional
        ``"sine"`` (default) ``x = a sin(2 pi f t)`` after a ramp-in period
        (amplitude ``a (1 - cos(pi f t)) / 2``); ``"triangle"``
        constant-velocity strokes ``+/- 4 a f`` from ``x = 0``;
        ``"random"`` band-limited random displacement, a flat spectrum from
        ``f / 10`` to ``f`` with random phases (seeded), ramped in over the
        first tenth and scaled to a peak of ``a``.
    noise : float, optional
        Force noise, as a fraction of each test's force RMS (white, normal,
        seeded), in [0, 1]; default 0.
    seed : int, optional
        Seed of the random phases and the noise (default 0).

    Returns
    -------
    pandas.DataFrame
        One row per sample, columns :data:`TEST_COLUMNS` (SI units): test id
        (0, 1, ... in the order amplitude, frequency, current, the last
        varying fastest), conditions and time series.

    Raises
    ------
    TypeError
        If ``model`` is not a damper model or an argument has a wrong type.
    ValueError
        If an argument is outside its range (the message names it).

    Examples
    --------
    >>> from mrcontrol.damper import SpencerBoucWen, test_rig
    >>> data = test_rig(SpencerBoucWen(), amplitudes=[0.01], frequencies=[2.0],
    ...                 currents=[0.0, 1.0])
    >>> sorted(data.groupby("test").size().to_dict().items())
    [(0, 2001), (1, 2001)]
    """
    import pandas as pd

    model = as_damper_model(model)
    amplitudes = _levels(amplitudes, "amplitudes", low=0.0, low_open=True)
    frequencies = _levels(frequencies, "frequencies", low=0.0, low_open=True)
    currents = _levels(currents, "currents", low=0.0, high=float(model.i_max))
    cycles = positive(cycles, "cycles")
    rate = positive(sample_rate, "sample_rate")
    waveform = choice(waveform, "waveform", WAVEFORMS)
    noise = real(noise, "noise", low=0.0, high=1.0)
    seed = integer(seed, "seed", low=0)
    if rate < 20.0 * max(frequencies):
        raise ValueError(f"sample_rate must be >= 20 samples per period of the highest "
                         f"frequency ({20.0 * max(frequencies):g} Hz), got {rate!r}")
    frames = {}
    combos = list(itertools.product(range(len(amplitudes)), range(len(frequencies)),
                                    currents))
    for fk, f in enumerate(frequencies):
        # one random signal per frequency: the same motion at every amplitude and current
        x, v, duration, breaks = _MOTIONS[waveform](1.0, f, cycles,
                                                     np.random.default_rng((seed, 0, fk)))
        times = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
        group = [k for k, c in enumerate(combos) if c[1] == fk]
        amps = np.array([amplitudes[combos[k][0]] for k in group])
        amps_i = np.array([combos[k][2] for k in group])
        forces = _integrate(model, x, v, amps, amps_i, times, breaks)
        for k, a, i, force in zip(group, amps, amps_i, forces):
            if noise:
                rms = np.sqrt(np.mean(force ** 2))
                force = force + noise * rms * np.random.default_rng(
                    (seed, 1, k)).standard_normal(force.size)
            frames[k] = pd.DataFrame({
                "test": k, "waveform": waveform, "amplitude": a, "frequency": f,
                "time": times, "displacement": a * x(times), "velocity": a * v(times),
                "current": i, "force": force})
    frames = [frames[k] for k in range(len(combos))]
    return pd.concat(frames, ignore_index=True)[list(TEST_COLUMNS)]


test_rig.__test__ = False        # a name pytest would otherwise collect


def _levels(values, name, **bounds):
    values = real_array(sequence(values, name), name, **bounds)
    if values.ndim != 1 or values.size == 0:
        raise ValueError(f"{name} must be a non-empty sequence of numbers, got {values!r}")
    return [float(v) for v in values]


def read_test_data(path, columns=None, units=None):
    """Read a measured test report (CSV or Parquet) into the shape of :func:`test_rig`.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv`` file or a ``.parquet`` / ``.pq`` file (Parquet needs
        pyarrow).
    columns : dict, optional
        Column names of the file by the names of :data:`TEST_COLUMNS`, e.g.
        ``{"displacement": "Disp", "force": "Load"}``; a name not given is
        read as it is.
    units : dict, optional
        Units of the file by quantity, e.g. ``{"displacement": "mm",
        "velocity": "mm/s", "force": "kN", "current": "mA"}``; see
        :data:`UNITS`. Default SI.

    Returns
    -------
    pandas.DataFrame
        Columns ``test``, ``time``, ``displacement``, ``velocity``,
        ``current``, ``force`` in SI and, where the file has them,
        ``waveform``, ``amplitude``, ``frequency``. Without a ``test``
        column the file is one test, ``0``.

    Raises
    ------
    ValueError
        If a required column (``time``, ``displacement``, ``velocity``,
        ``current``, ``force``) is missing, a value is NaN or not a number,
        time does not increase within a test, a unit is unknown, or the
        file type is not CSV or Parquet.
    TypeError
        If ``columns`` or ``units`` is not a dict of strings.
    """
    import pandas as pd

    path = file_path(path, "path")
    columns = mapping({} if columns is None else columns, "columns")
    units = mapping({} if units is None else units, "units")
    for key, value in columns.items():
        choice(key, "a key of columns", TEST_COLUMNS)
        if not isinstance(value, str):
            raise TypeError(f"columns[{key!r}] must be a column name (str), got {value!r}")
    for key, value in units.items():
        choice(key, "a key of units", tuple(UNITS))
        choice(value, f"units[{key!r}]", tuple(UNITS[key]))
    suffix = path.suffix.lower()
    if suffix == ".csv":
        raw = pd.read_csv(path)
    elif suffix in (".parquet", ".pq"):
        raw = pd.read_parquet(path)
    else:
        raise ValueError(f"path must name a .csv or .parquet file, got {str(path)!r}")
    out = {}
    for name in TEST_COLUMNS:
        source = columns.get(name, name)
        if source not in raw.columns:
            if name in _REQUIRED or name in columns:
                raise ValueError(f"column {source!r} ({name}) is missing from {str(path)!r}; "
                                 f"the file has {list(raw.columns)}")
            continue
        series = raw[source]
        if name == "waveform":
            out[name] = series.astype(str)
            continue
        if name == "test":
            out[name] = series
            continue
        values = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ValueError(f"column {source!r} ({name}) holds NaN or a value that is not a "
                             f"number, first at row {row}: {series.iloc[row]!r}")
        out[name] = values * UNITS[name][units.get(name, next(iter(UNITS[name])))]
    frame = pd.DataFrame(out)
    if "test" not in frame:
        frame.insert(0, "test", 0)
    ordered = [c for c in TEST_COLUMNS if c in frame]
    return check_test_data(frame[ordered], "path")


def check_test_data(data, name="data"):
    """``data`` if it is a test-data frame: the columns, finite, time increasing per test.

    Returns a copy with the required columns as floats, sorted by test
    (stable, keeping each test's order) and indexed by each row's position in
    ``data`` (so values given per row of ``data`` follow their rows). Errors
    name ``name`` and the column or test at fault.
    """
    import pandas as pd

    if not isinstance(data, pd.DataFrame):
        raise TypeError(f"{name} must be a pandas.DataFrame of test data (columns "
                        f"{', '.join(TEST_COLUMNS)}), got {type(data).__name__}")
    missing = [c for c in ("test", *_REQUIRED) if c not in data.columns]
    if missing:
        raise ValueError(f"{name} lacks the column(s) {missing}; test data needs "
                         f"{['test', *_REQUIRED]}")
    data = data.reset_index(drop=True)      # (a copy, indexed by row position)
    for column in _REQUIRED:
        values = pd.to_numeric(data[column], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ValueError(f"{name}: column {column!r} holds NaN or a value that is not a "
                             f"finite number, first at row {row} (test "
                             f"{data['test'].iloc[row]!r})")
        data[column] = values
    if data["test"].isna().any():
        raise ValueError(f"{name}: column 'test' holds NaN")
    for test, group in data.groupby("test", sort=False):
        t = group["time"].to_numpy()
        if t.size < 3:
            raise ValueError(f"{name}: test {test!r} has {t.size} samples; at least 3 needed")
        if np.any(np.diff(t) <= 0):
            k = int(np.flatnonzero(np.diff(t) <= 0)[0])
            raise ValueError(f"{name}: time must increase within a test; test {test!r} goes "
                             f"from {t[k]!r} s to {t[k + 1]!r} s at its sample {k + 1}")
    order = np.argsort(pd.factorize(data["test"])[0], kind="stable")
    return data.iloc[order]

"""Linear analysis of the passive quarter car: modes and transmissibility."""

from __future__ import annotations

import cmath
import numbers
from dataclasses import dataclass

import control
import numpy as np

from ..blocks.checks import choice, real, real_array
from ..model.params import QuarterCarParams
from ..model.plant import passive_statespace
from ..model.signals import OUTPUT_NAMES, check_signal_names
from .plotting import _LINESTYLES, _gain_unit, _plot_gains, controller_styles

__all__ = [
    "Mode",
    "passive_modes",
    "undamped_natural_frequencies",
    "transmissibility",
    "plot_transmissibility",
    "DEFAULT_TRANSMISSIBILITY_OUTPUTS",
]

#: Outputs of :func:`transmissibility` by default.
DEFAULT_TRANSMISSIBILITY_OUTPUTS = ("x_p", "x_s", "x_us", "a_p")

_MASSES = ("seat", "sprung", "unsprung")


@dataclass(frozen=True)
class Mode:
    """One vibration mode of the passive car.

    Attributes
    ----------
    natural_frequency : float
        Natural frequency ``|lambda| / (2 pi)`` (Hz).
    damped_frequency : float
        Damped frequency ``Im(lambda) / (2 pi)`` (Hz).
    damping_ratio : float
        Damping ratio ``-Re(lambda) / |lambda|``.
    dominant_mass : str
        ``"seat"``, ``"sprung"`` or ``"unsprung"``: the mass that holds the
        largest share of the mode's kinetic energy.
    shape : numpy.ndarray
        Displacement amplitudes of seat, body and wheel, normalised to a
        largest amplitude of 1.
    energy_fractions : numpy.ndarray
        Shares of the modal kinetic energy ``m_i |phi_i|^2`` held by seat,
        body and wheel (they sum to 1).
    eigenvalue : complex
        The eigenvalue with positive imaginary part.
    """

    natural_frequency: float
    damped_frequency: float
    damping_ratio: float
    dominant_mass: str
    shape: np.ndarray
    energy_fractions: np.ndarray
    eigenvalue: complex

    def __post_init__(self):
        for name in ("natural_frequency", "damped_frequency", "damping_ratio"):
            object.__setattr__(self, name, real(getattr(self, name), name))
        choice(self.dominant_mass, "dominant_mass", ("seat", "sprung", "unsprung"))
        object.__setattr__(self, "shape", real_array(self.shape, "shape"))
        object.__setattr__(self, "energy_fractions",
                           real_array(self.energy_fractions, "energy_fractions"))
        if isinstance(self.eigenvalue, (bool, np.bool_)) or \
                not isinstance(self.eigenvalue, numbers.Complex):
            raise TypeError(f"eigenvalue must be a complex number, got {self.eigenvalue!r}")
        try:
            finite = cmath.isfinite(complex(self.eigenvalue))
        except OverflowError:
            finite = False
        if not finite:
            raise ValueError(f"eigenvalue must be finite, got {self.eigenvalue!r}")

    def __repr__(self):
        return (f"Mode({float(self.natural_frequency):.3f} Hz, "
                f"zeta={float(self.damping_ratio):.3f}, {self.dominant_mass})")


def passive_modes(car=None):
    """Vibration modes of the passive car (``F_MR = 0``), lowest first.

    Parameters
    ----------
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.

    Returns
    -------
    list of Mode
        One entry per oscillatory mode. An overdamped (real) mode is listed
        with ``damped_frequency = 0`` and ``damping_ratio = 1``.

    Examples
    --------
    >>> import mrcontrol
    >>> [round(m.natural_frequency, 3) for m in mrcontrol.passive_modes()]
    [1.672, 4.861, 12.325]
    """
    p = QuarterCarParams.coerce(car, "car")
    masses = np.array([p.m_p, p.m_s, p.m_us])
    sys = passive_statespace(p)
    eigenvalues, vectors = np.linalg.eig(sys.A)
    modes = []
    for value, vector in zip(eigenvalues, vectors.T):
        if value.imag < 0 or (value.imag == 0 and any(
                np.isclose(value, m.eigenvalue) for m in modes)):
            continue
        displacement = np.abs(vector[:3])
        shape = displacement / displacement.max()
        energy = masses * shape**2
        energy = energy / energy.sum()
        wn = abs(value)
        modes.append(Mode(
            natural_frequency=float(wn / (2 * np.pi)),
            damped_frequency=float(value.imag / (2 * np.pi)),
            damping_ratio=float(-value.real / wn) if value.imag else 1.0,
            dominant_mass=_MASSES[int(np.argmax(energy))],
            shape=shape,
            energy_fractions=energy,
            eigenvalue=complex(value),
        ))
    return sorted(modes, key=lambda m: m.natural_frequency)


def undamped_natural_frequencies(car=None):
    """Natural frequencies (Hz) of the car with all damping removed.

    Parameters
    ----------
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.

    Returns
    -------
    numpy.ndarray, shape (3,)
        Frequencies in ascending order.
    """
    p = QuarterCarParams.coerce(car, "car")
    # The stiffness block of A is -M^-1 K, whatever the damping.
    stiffness_over_mass = -passive_statespace(p).A[3:, :3]
    return np.sort(np.sqrt(np.linalg.eigvals(stiffness_over_mass).real)) / (2 * np.pi)


def transmissibility(car=None, outputs=DEFAULT_TRANSMISSIBILITY_OUTPUTS, omega=None):
    """Frequency response of the passive car from the road ``x_r``.

    Parameters
    ----------
    car : QuarterCarParams or dict, optional
        Plant parameters; the paper's values by default.
    outputs : sequence of str, optional
        Plant outputs (see :data:`mrcontrol.model.OUTPUT_NAMES`); by default seat,
        body and wheel displacement and seat acceleration. Displacement
        ratios are dimensionless, an acceleration ratio is in 1/s^2.
    omega : array_like, optional
        Angular frequencies (rad/s); 0.1-100 Hz, 2000 points by default.

    Returns
    -------
    control.FrequencyResponseData
        Input ``x_r``, the requested outputs by name.

    Raises
    ------
    ValueError
        If an output name is unknown or ``omega`` is not positive and finite.

    Examples
    --------
    >>> import numpy as np, mrcontrol
    >>> frd = mrcontrol.transmissibility(outputs=["x_p"])
    >>> round(float(np.abs(frd.complex).max()), 1)
    8.8
    """
    outputs = check_signal_names(outputs, OUTPUT_NAMES, "outputs")
    if omega is None:
        omega = 2 * np.pi * np.logspace(-1, 2, 2000)
    omega = real_array(omega, "omega", low=0.0, low_open=True)
    if omega.ndim != 1 or not 0 < omega.size <= 1_000_000:
        raise ValueError("omega must be a 1-D array of 1 to 1e6 finite frequencies > 0 "
                         f"(rad/s), got shape {omega.shape}")
    sys = passive_statespace(car)
    sub = sys[outputs, ["x_r"]]
    response = control.frequency_response(sub, omega)
    return control.FrequencyResponseData(
        response.complex.reshape(len(outputs), 1, omega.size), omega,
        inputs=["x_r"], outputs=outputs, name="transmissibility")


def plot_transmissibility(data=None, *, phase=False, Hz=True, dB=False, ax=None, title=None,
                          figsize=None):
    """Gains of a transmissibility, displacement ratios and accelerations apart.

    The gains from the road displacement have different units: a
    displacement over ``x_r`` is dimensionless, an acceleration over
    ``x_r`` is in 1/s^2 (a velocity in 1/s, a force in N/m). Each unit gets
    its own column of axes, never one y-axis for two units, with the unit
    in its label; magnitudes are on log-log axes (or in dB).

    Parameters
    ----------
    data : control.FrequencyResponseData or dict, optional
        Result of :func:`transmissibility` (every output drawn; computed
        with the defaults if omitted), or ``{label: frd}`` to compare
        several, each label in its colour (:func:`mrcontrol.analysis.controller_color`).
    phase : bool, optional
        Add a row of phase axes (deg) under the magnitudes; default False.
    Hz : bool, optional
        Frequency in Hz (default) or rad/s.
    dB : bool, optional
        Magnitude in dB (re 1 of the axes' unit) rather than on a log
        scale; default False.
    ax : array of matplotlib.axes.Axes, optional
        Axes to draw in, of the shape of the figure (``(1 + phase,
        n_units)``); by default a new figure with constrained layout and the
        legend right of the axes.
    title : str, optional
        Figure title; ``"Transmissibility from x_r"`` by default.
    figsize : (float, float), optional
        Size of a new figure (inches).

    Returns
    -------
    control.ControlPlot
        ``axes`` and ``lines`` of shape ``(1 + phase, n_units)``: row 0 the
        magnitudes, row 1 the phases; the columns in the order
        dimensionless, 1/s, 1/s^2, N/m. (Earlier versions drew every
        output on one :func:`control.bode_plot` axes, in dB.)

    Raises
    ------
    TypeError
        If ``data`` is not a frequency response or a dict of them.
    ValueError
        If a dict is empty or ``ax`` has another number of axes.

    Examples
    --------
    >>> import mrcontrol
    >>> cplt = mrcontrol.plot_transmissibility(phase=True)
    >>> cplt.axes.shape, cplt.axes[0, 1].get_ylabel()
    ((2, 2), '|a / x_r| (1/s^2)')
    """
    if data is None:
        data = transmissibility()
    single = isinstance(data, control.FrequencyResponseData)
    if not single and not (isinstance(data, dict) and all(
            isinstance(d, control.FrequencyResponseData) for d in data.values())):
        raise TypeError("data must be a control.FrequencyResponseData or a dict "
                        f"{{label: FrequencyResponseData}}, got {type(data).__name__}")
    if not single and not data:
        raise ValueError("data must hold at least one frequency response")
    curves = []
    if single:
        for k, output in enumerate(data.output_labels):
            curves.append((f"{output}/x_r", data, output, {"color": f"C{k}"}))
    else:
        styles = controller_styles([str(label) for label in data])
        for label, frd in data.items():
            style, seen = styles[str(label)], {}
            several = len(frd.output_labels) > 1
            start = _LINESTYLES.index(style["linestyle"])
            for output in frd.output_labels:      # outputs in one axes: other line styles
                unit = _gain_unit(output)[0]
                j = seen[unit] = seen.get(unit, -1) + 1
                curves.append((f"{label}: {output}/x_r" if several else str(label), frd, output,
                               {"color": style["color"],
                                "linestyle": _LINESTYLES[(start + j) % len(_LINESTYLES)]}))
    return _plot_gains(curves, phase=phase, Hz=Hz, dB=dB, ax=ax, figsize=figsize,
                       title="Transmissibility from x_r" if title is None else title)

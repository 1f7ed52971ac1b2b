"""Physical parameters of the 3-DOF quarter car with passenger seat.

The defaults are the values of the source paper (Section V), in SI units.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..blocks.checks import real

__all__ = ["QuarterCarParams", "GRAVITY"]

#: Standard gravity (m/s^2), used for static loads.
GRAVITY = 9.80665

_POSITIVE = {"low": 0.0, "low_open": True}
#: Accepted range of every field (keyword arguments of ``_checks.real``).
PARAM_RANGES = {"m_p": _POSITIVE, "c_p": _POSITIVE, "k_p": _POSITIVE, "m_s": _POSITIVE,
                "c_s": {"low": 0.0}, "k_s": _POSITIVE, "m_us": _POSITIVE, "k_t": _POSITIVE}


@dataclass(frozen=True)
class QuarterCarParams:
    """Masses, stiffnesses and damping of the quarter car with seat (SI units).

    All fields must be finite and strictly positive, except the basal
    damping ``c_s``, which may be zero (a car whose only suspension damper is
    the MR damper). The defaults are the paper's values; ``m_us`` and
    ``k_t`` are printed there as ``m_r`` and ``k_r``.

    Parameters
    ----------
    m_p : float
        Seat and passenger mass (kg), default 50.
    c_p : float
        Seat damping coefficient (N s/m), default 1000.
    k_p : float
        Seat stiffness (N/m), default 40e3.
    m_s : float
        Sprung (body) mass of the quarter car (kg), default 350.
    c_s : float
        Basal (passive) suspension damping (N s/m), >= 0, default 1000. It
        acts in parallel with any damper force ``F_MR``.
    k_s : float
        Suspension spring stiffness (N/m), default 60e3.
    m_us : float
        Unsprung (wheel) mass (kg), default 40.
    k_t : float
        Tyre stiffness (N/m), default 180e3.

    Raises
    ------
    ValueError
        If a field is not a finite positive number.
    TypeError
        If a field is not a real number.

    Examples
    --------
    >>> from mrcontrol import QuarterCarParams
    >>> p = QuarterCarParams(c_s=1500.0)
    >>> p.static_load
    4314.926
    """

    m_p: float = 50.0
    c_p: float = 1000.0
    k_p: float = 40e3
    m_s: float = 350.0
    c_s: float = 1000.0
    k_s: float = 60e3
    m_us: float = 40.0
    k_t: float = 180e3

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = real(getattr(self, field.name), f"QuarterCarParams.{field.name}",
                         **PARAM_RANGES[field.name])
            object.__setattr__(self, field.name, value)

    @classmethod
    def coerce(cls, car, argument="car"):
        """A :class:`QuarterCarParams` from ``None`` (the paper's), itself or a dict.

        Parameters
        ----------
        car : QuarterCarParams, dict or None
            Parameters, a dict of fields, or ``None`` for the defaults.
        argument : str, optional
            The caller's argument name, for error messages; ``"car"`` by
            default.

        Returns
        -------
        QuarterCarParams

        Raises
        ------
        TypeError
            If ``car`` is of another type.
        ValueError
            If a dict names an unknown field.
        """
        if car is None:
            return cls()
        if isinstance(car, cls):
            return car
        if isinstance(car, dict):
            unknown = sorted(set(car) - {f.name for f in dataclasses.fields(cls)})
            if unknown:
                raise ValueError(
                    f"{argument}: unknown QuarterCarParams field(s) {unknown}; valid fields are "
                    f"{', '.join(f.name for f in dataclasses.fields(cls))}")
            return cls(**car)
        raise TypeError(
            f"{argument} must be a QuarterCarParams, a dict of its fields or None, "
            f"got {type(car).__name__}")

    @property
    def total_mass(self):
        """Seat, body and wheel mass together (kg)."""
        return self.m_p + self.m_s + self.m_us

    @property
    def static_load(self):
        """Static tyre load ``(m_p + m_s + m_us) g`` (N)."""
        return round(self.total_mass * GRAVITY, 9)

    def replace(self, **changes):
        """Return a copy with some fields changed (validated again).

        Parameters
        ----------
        **changes : float
            New values by field name.

        Returns
        -------
        QuarterCarParams
        """
        names = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - names
        if unknown:
            raise ValueError(
                f"unknown QuarterCarParams field(s) {sorted(unknown)}; "
                f"valid fields are {sorted(names)}")
        return dataclasses.replace(self, **changes)

    def as_dict(self):
        """Return the parameters as a plain ``dict`` of floats."""
        return dataclasses.asdict(self)

"""The damper-model protocol: what every MR-damper model gives the blocks.

A damper model describes a controllable damper by its state, its force and,
optionally, the current that gives a desired force. :class:`DamperModel`
states that contract; the damper block (:func:`mrcontrol.damper.mr_damper`), the
inverse block (:func:`mrcontrol.damper.damper_inverse`) and
:func:`mrcontrol.closed_loop` use nothing else, so a user's model that
implements it works wherever the built-in ones do::

    state' = derivative_xp(state, velocity, current)
    F_MR   = force_xp(state, velocity, current)
    i      = current_xp(F_desired, velocity, state)     (the inverse, optional)

Signs and units: ``velocity`` is the piston velocity ``v_rel`` in m/s
(positive in extension), ``current`` the coil current in A, forces in N,
positive when they resist extension (the ``F_MR`` convention).
"""

from __future__ import annotations

import abc
import numbers

import numpy as np

from ..blocks.checks import positive, real_array
from ..blocks.declaration import namespace

__all__ = ["DamperModel"]


class DamperModel(abc.ABC):
    """Base class and protocol of an MR-damper model.

    A model defines the attributes and the *array-level* functions below;
    it inherits the validated public methods :meth:`state_derivative`,
    :meth:`state_force` and :meth:`state_current`. The blocks only read the
    attributes and call the array-level functions, so an object that defines
    them without subclassing works in the blocks too.

    Attributes
    ----------
    i_max : float
        Largest coil current in A (> 0). Every current reaching the model
        from a block is saturated to [0, i_max] first.
    state_names : tuple of str
        Names of the model's states, in order; ``()`` for a static model.
        The blocks name their states so.
    force_reads_current : bool
        Whether the force depends on the current at the same instant
        (direct feedthrough of the block input ``i``); default True.
        ``False`` for a model whose current acts through a state (a coil
        filter, as in :class:`~mrcontrol.damper.SpencerBoucWen`).
    state_reads_current : bool
        Whether :meth:`derivative_xp` depends on the current; default True.
        The inverse block runs its own copy of the model's state, and reads
        the current flowing in the damper only where this is True.
    array_api : bool
        Whether the array-level functions are written for any array
        namespace (default True). ``False`` for a model written with numpy
        calls: the blocks then say so, and the engines run it on numpy
        rather than JAX.
    max_step : float or None
        Largest fixed integration step (s) that resolves the model's state
        dynamics (its fastest time constant), or None (default) for no limit
        below the engines' default; the blocks declare it to the fixed-step
        engines.

    Notes
    -----
    The array-level functions :meth:`derivative_xp`, :meth:`force_xp` and
    :meth:`current_xp` do no validation and must be written for any array
    namespace, ``xp = mrcontrol.blocks.namespace(state, velocity, current)``
    (numpy for numpy arrays, ``jax.numpy`` under the JAX engine, which calls
    them with traced arrays: no Python ``if`` on values, no in-place
    updates, no numpy calls on the arguments). They broadcast over a trailing
    batch axis: ``state`` is ``(n_states,)`` or ``(n_states, N)``, the other
    arguments scalars or ``(N,)``; ``force_xp`` and ``current_xp`` return the
    broadcast shape (``()`` or ``(N,)``), ``derivative_xp`` the shape of
    ``state``. A model with two force curves picked by the sign of the piston
    acceleration (Choi) also offers ``with_branch(branch)``, which returns
    the model with another :class:`~mrcontrol.damper.AccelerationBranch`.

    Examples
    --------
    A viscous damper whose coefficient follows the current through a
    first-order coil lag (state ``c``, N s/m):

    >>> import mrcontrol
    >>> from mrcontrol.blocks import namespace
    >>> class LaggedViscous(mrcontrol.damper.DamperModel):
    ...     state_names = ("c",)
    ...     force_reads_current = False
    ...     i_max = 2.0
    ...     def derivative_xp(self, state, velocity, current):
    ...         xp = namespace(state, velocity, current)
    ...         return xp.stack([(500.0 + 1000.0 * current - state[0]) / 0.01
    ...                          + 0.0 * velocity])
    ...     def force_xp(self, state, velocity, current):
    ...         return state[0] * velocity
    >>> model = LaggedViscous()
    >>> float(model.state_force([1500.0], 0.1, 1.0))
    150.0
    >>> model.has_inverse
    False
    """

    #: Names of the model's states (``()``: a static model).
    state_names = ()
    #: Whether the force reads the current at the same instant.
    force_reads_current = True
    #: Whether the state derivative reads the current.
    state_reads_current = True
    #: Whether the array-level functions run under any array namespace (JAX too).
    array_api = True
    #: Largest fixed step (s) that resolves the state dynamics; None: no limit.
    max_step = None

    @property
    def n_states(self):
        """Number of states, ``len(state_names)``."""
        return len(self.state_names)

    @property
    def has_inverse(self):
        """True if the model offers :meth:`current_xp` (a force controller needs it)."""
        return type(self).current_xp is not DamperModel.current_xp

    @property
    def cache_key(self):
        """Hashable description of everything the functions compute with, or ``None``.

        Two models with equal keys must compute the same functions; the
        blocks use it so that a rebuilt loop reuses a compiled simulation.
        ``None`` (the default) identifies a block by its function objects.
        """
        return None

    # -- array level: no validation, any namespace --------------------------
    def derivative_xp(self, state, velocity, current):
        """State derivative, shape of ``state`` (array level, no validation).

        Parameters
        ----------
        state : array
            ``(n_states,)`` or ``(n_states, N)``.
        velocity : array
            Piston velocity in m/s, scalar or ``(N,)``.
        current : array
            Coil current in A, already saturated to [0, i_max].

        Returns
        -------
        array
            ``d state / dt``. The default serves a static model (no state).
        """
        if self.n_states:
            raise NotImplementedError(
                f"{type(self).__name__} has states {tuple(self.state_names)} and must define "
                "derivative_xp(state, velocity, current)")
        xp = namespace(state, velocity, current)
        return xp.zeros((0, *xp.asarray(0.0 * velocity + 0.0 * current).shape))

    @abc.abstractmethod
    def force_xp(self, state, velocity, current):
        """Damper force in N (array level, no validation).

        Parameters
        ----------
        state, velocity, current : array
            As for :meth:`derivative_xp`.

        Returns
        -------
        array
            ``F_MR``, the broadcast shape of ``velocity`` and ``current``.
        """

    def current_xp(self, force, velocity, state):
        """Current in [0, i_max] that gives a desired force (array level, optional).

        Where the force is achievable, ``force_xp(state, velocity,
        current_xp(force, velocity, state)) == force``; elsewhere the nearest
        achievable current. A model without an inverse leaves this undefined
        (:attr:`has_inverse` is then False) and works with current
        controllers only.

        Parameters
        ----------
        force : array
            Desired force in N, finite.
        velocity : array
            Piston velocity in m/s.
        state : array
            The model's state, as for :meth:`derivative_xp`.

        Returns
        -------
        array
            Current in A, within [0, i_max].
        """
        raise NotImplementedError(f"{type(self).__name__} offers no inverse (current_xp)")

    # -- validated public methods ------------------------------------------
    def state_derivative(self, state, velocity, current):
        """State derivative for a state, piston velocity and current.

        Parameters
        ----------
        state : array_like
            ``(n_states,)`` or ``(n_states, N)``.
        velocity : float or array_like
            Piston velocity in m/s.
        current : float or array_like
            Coil current in A, within [0, i_max].

        Returns
        -------
        ndarray
            Same shape as ``state``.

        Raises
        ------
        ValueError
            If an argument is NaN or infinite, the state has the wrong shape,
            the current is outside [0, i_max] or the result is not finite.
        """
        return self._evaluate(self.derivative_xp, "the state derivative", state, velocity,
                              current)

    def state_force(self, state, velocity, current):
        """Damper force in N (positive resisting extension).

        Parameters
        ----------
        state, velocity, current
            As for :meth:`state_derivative`.

        Returns
        -------
        ndarray
            Force in N, the broadcast shape of ``velocity`` and ``current``.

        Raises
        ------
        ValueError
            As for :meth:`state_derivative`.
        """
        return self._evaluate(self.force_xp, "the force", state, velocity, current)

    def _evaluate(self, function, what, state, velocity, current):
        """``function(state, velocity, current)`` after the checks, as a finite array."""
        state, velocity, current = self._checked(state, velocity, current)
        with np.errstate(all="ignore"):
            out = np.asarray(function(state, velocity, current), dtype=float)
        return _finite(out, what, velocity)

    def state_current(self, force, velocity, state):
        """Current in [0, i_max] giving a desired force, the nearest one where none does.

        Parameters
        ----------
        force : float or array_like
            Desired force in N, ``F_MR`` convention.
        velocity : float or array_like
            Piston velocity in m/s.
        state : array_like
            ``(n_states,)`` or ``(n_states, N)``.

        Returns
        -------
        ndarray
            Current in A.

        Raises
        ------
        NotImplementedError
            If the model offers no inverse.
        ValueError
            If an argument is NaN or infinite or the state has the wrong shape.
        """
        if not self.has_inverse:
            raise NotImplementedError(f"{type(self).__name__} offers no inverse (current_xp)")
        force = real_array(force, "force")
        state, velocity, _ = self._checked(state, velocity, 0.0)
        with np.errstate(all="ignore"):
            out = np.asarray(self.current_xp(force, velocity, state), dtype=float)
        return _finite(out, "the current", velocity)

    def _checked(self, state, velocity, current):
        state = real_array(state, "state")
        if state.ndim not in (1, 2) or state.shape[0] != self.n_states:
            raise ValueError(f"state must have shape ({self.n_states},) or ({self.n_states}, N) "
                             f"(states {tuple(self.state_names)}), got shape {state.shape}")
        velocity = real_array(velocity, "velocity")
        current = real_array(current, "current")
        if np.any(current < 0) or np.any(current > self.i_max):
            raise ValueError(f"current must be within [0, {self.i_max}] A, got {current!r}")
        return state, velocity, current


def _finite(values, what, velocity):
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{what} is not finite at velocity {velocity!r} m/s (the model "
                         "overflows the float range there)")
    return values


def as_damper_model(model, argument="model"):
    """``model`` if it implements :class:`DamperModel`'s attributes and functions.

    Duck-typed: a subclass passes, and so does any object with ``i_max``,
    ``state_names``, ``force_xp`` and (with states) ``derivative_xp``.
    Raises ``TypeError`` naming ``argument`` and what is missing.
    """
    if isinstance(model, type):
        raise TypeError(f"{argument} must be a damper model instance "
                        f"(mrcontrol.damper.DamperModel), got the class {model.__name__}; "
                        "call it")
    missing = [] if callable(getattr(model, "force_xp", None)) else ["force_xp"]
    names = getattr(model, "state_names", None)
    if not isinstance(names, (tuple, list)) or not all(isinstance(s, str) for s in names):
        missing.append("state_names (a tuple of str)")
    elif names and not callable(getattr(model, "derivative_xp", None)):
        missing.append("derivative_xp")
    i_max = getattr(model, "i_max", None)
    if isinstance(i_max, bool) or not isinstance(i_max, numbers.Real) or \
            not np.isfinite(i_max) or i_max <= 0:
        missing.append("i_max (a number > 0)")
    if missing:
        raise TypeError(
            f"{argument} must be a damper model implementing mrcontrol.damper.DamperModel "
            f"(i_max, state_names, derivative_xp, force_xp, optionally current_xp); "
            f"{type(model).__name__} lacks {', '.join(missing)}")
    return model


def offers_inverse(model):
    """Whether a (checked) damper model offers ``current_xp``."""
    flag = getattr(model, "has_inverse", None)
    if isinstance(flag, bool):
        return flag
    return callable(getattr(model, "current_xp", None))


def model_max_step(model):
    """A model's ``max_step`` (s), or None where it declares none (checked > 0)."""
    value = getattr(model, "max_step", None)
    if value is None:
        return None
    return positive(value, f"damper model {type(model).__name__}.max_step")


def declared(model, flag):
    """A model's ``force_reads_current``, ``state_reads_current`` or ``array_api``.

    True where the model does not declare it.
    """
    return bool(getattr(model, flag, True))

"""MR-damper blocks for python-control: damper, current driver, inverse model.

Signals
-------
``damper``  (:func:`mr_damper`)
    inputs ``v_rel`` (piston velocity, m/s, positive in extension) and ``i``
    (coil current actually flowing, A); output ``F_MR`` (N, positive when
    resisting extension); the states of the damper model (Choi: ``z``, the
    branch filter; Bouc-Wen: ``x, y, z, u``).
``driver``  (:func:`current_driver`)
    input ``i_cmd`` (A), output ``i`` (A): saturation to [0, i_max] and an
    optional first-order lag (state ``i``).
``inverse`` (:func:`damper_inverse`)
    inputs ``F_desired`` (N, F_MR convention) and ``v_rel`` (m/s), and ``i``
    (A) for a model whose state reads the current; output ``i_cmd`` (A) in
    [0, i_max]; the states of the damper model (its own copy, following the
    same ``v_rel`` and current as the damper's).

Both damper blocks are built from a :class:`~mrcontrol.damper.DamperModel`
and call only its protocol functions, so a user's model works in them.

Parameters are bound (``functools.partial`` of module-level functions, so
that a block pickles) when a block is built; the blocks carry no
python-control ``params``, so nothing collides when ``interconnect`` merges
the parameters of all blocks. Build a new block to change a value.

All update and output functions broadcast over a trailing batch axis: states
``(n_states, N)`` and inputs ``(n_inputs, N)`` give ``(n, N)``; 1-D gives 1-D.

A current outside [0, i_max] reaching a block is saturated, not rejected
(the solver may probe such values; a real coil cannot exceed them). The
direct API (:meth:`ChoiPolynomialDamper.force`) raises instead. A NaN input
raises ``ValueError`` naming the signal and the time (numpy arrays; under
JAX the engines report the non-finite response), except the inverse's
``F_desired``: a non-finite desired force (a dead sensor upstream, a
controller's infinity) gives a NaN ``i_cmd``, an invalid command that
:func:`mrcontrol.failsafe` replaces; without a fail-safe the driver refuses
it.
"""

from functools import partial

import numpy as np

from ..blocks.checks import positive
from ..blocks.declaration import make_block, namespace
from ._checks import check_block_signals
from .boucwen import SpencerBoucWen
from .choi import ChoiPolynomialDamper
from .model import as_damper_model, declared, model_max_step, offers_inverse

__all__ = ["mr_damper", "current_driver", "damper_inverse", "bouc_wen_damper"]


def _model(model, branch):
    """The checked damper model, with ``branch`` for a two-branch model."""
    model = as_damper_model(ChoiPolynomialDamper() if model is None else model, "model")
    with_branch = getattr(model, "with_branch", None)
    if callable(with_branch):
        return with_branch(branch)        # the default branch mechanism where None
    if branch is not None:
        raise TypeError(f"branch applies to two-branch models (with with_branch, e.g. Choi) "
                        f"only; {type(model).__name__} has its own state")
    return model


def _key(kind, model, *extra):
    key = getattr(model, "cache_key", None)
    return None if key is None else (kind, key, *extra)


def _attach(block, model):
    # The model travels with its block: closed_loop pairs the block with
    # the inverse of that model.
    block.damper_model = model
    # its stiff states, for the engines' linearly implicit scheme (engine.graph.stiff_states)
    block.mrcontrol_stiff_states = tuple(getattr(model, "stiff_states", ()))
    return block


def mr_damper(model=None, *, branch=None, name="damper"):
    """MR damper as a python-control block, from any damper model.

    Parameters
    ----------
    model : DamperModel, optional
        Damper model (:class:`ChoiPolynomialDamper`, :class:`SpencerBoucWen`
        or a user's :class:`DamperModel`); default
        ``ChoiPolynomialDamper()`` (corrected coefficients, viscous
        extrapolation, i_max = 2 A).
    branch : AccelerationBranch, optional
        Branch mechanism of a two-branch model (Choi); default
        ``AccelerationBranch()`` (tau = 1 ms, a_eps = 0.1 m/s^2).
    name : str, optional
        Block name, default ``"damper"``.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``v_rel`` (m/s), ``i`` (A); output ``F_MR`` (N); the states of
        the model (``state_names``; Choi: ``z``, start it at the initial
        piston velocity, 0 from rest). The current is saturated to
        [0, model.i_max]. The block carries its model as
        ``block.damper_model`` (for a Choi model with its branch mechanism, a
        :class:`BranchedDamper`).

    Raises
    ------
    TypeError
        If ``model`` does not implement :class:`DamperModel`, or ``branch``
        is given for a model without a branch mechanism or is not an
        :class:`AccelerationBranch`.

    Examples
    --------
    >>> import numpy as np
    >>> from mrcontrol.damper import mr_damper
    >>> d = mr_damper()
    >>> d.input_labels, d.output_labels
    (['v_rel', 'i'], ['F_MR'])
    >>> d.outfcn(0.0, np.zeros((1, 3)), np.array([[0.1] * 3, [0.0, 1.0, 2.0]]), {}).shape
    (1, 3)
    """
    model = _model(model, branch)
    inputs = ("v_rel", "i")
    reads = inputs if declared(model, "force_reads_current") else ("v_rel",)
    at = (model, name, model.i_max)
    block = make_block(partial(_damper_rate, *at) if model.state_names else None,
                       partial(_damper_force, *at), inputs=inputs,
                       outputs=["F_MR"], states=model.state_names, name=name,
                       feedthrough={"F_MR": reads}, array_api=declared(model, "array_api"),
                       rebuild=partial(_renamed, mr_damper, model),
                       key=_key("damper", model), max_step=model_max_step(model))
    return _attach(block, model)


# The blocks' functions are module-level functions bound with partial (not
# closures), so that a block and a loop built from it pickle.

def _renamed(factory, model, name):
    return factory(model, name=name)


def _damper_rate(model, name, i_max, t, x, u, params):
    u = check_block_signals(name, ("v_rel", "i"), u, t)
    return model.derivative_xp(x, u[0], namespace(x, u).clip(u[1], 0.0, i_max))


def _damper_force(model, name, i_max, t, x, u, params):
    u = check_block_signals(name, ("v_rel", "i"), u, t)
    xp = namespace(x, u)
    return xp.asarray(model.force_xp(x, u[0], xp.clip(u[1], 0.0, i_max)))[None, ...]


def bouc_wen_damper(model=None, name="damper"):
    """Spencer Bouc-Wen damper block, interchangeable with the Choi block.

    Parameters
    ----------
    model : SpencerBoucWen, optional
        Default ``SpencerBoucWen()``.
    name : str, optional
        Block name, default ``"damper"``.

    Returns
    -------
    control.NonlinearIOSystem
        :func:`mr_damper` of the model: inputs ``v_rel`` (m/s), ``i`` (A);
        output ``F_MR`` (N); states ``x, y, z, u`` (all 0 at rest), ``z``
        declared stiff (the engines' ROS3 scheme; :data:`BOUC_WEN_SOLVER_SETTINGS`
        for the adaptive python-control reference).

    Raises
    ------
    TypeError
        If ``model`` is not a :class:`SpencerBoucWen`.

    Examples
    --------
    >>> from mrcontrol.damper import bouc_wen_damper
    >>> bouc_wen_damper().state_labels
    ['x', 'y', 'z', 'u']
    """
    if model is None:
        model = SpencerBoucWen()
    if not isinstance(model, SpencerBoucWen):
        raise TypeError(f"model must be a SpencerBoucWen, got {type(model).__name__}")
    return mr_damper(model, name=name)


def damper_inverse(model=None, i_max=None, *, branch=None, name="inverse"):
    """Inverse damper model as a block: desired force -> current command.

    The block runs its own copy of the model's state (for Choi the branch
    filter, for Bouc-Wen ``x, y, z, u``), driven by the same ``v_rel`` and,
    where the state reads it, the current flowing in the damper: started from
    the damper's initial state it follows the damper's state exactly, and
    the output is the current that gives the desired force at that state
    (:meth:`DamperModel.current_xp`).

    Parameters
    ----------
    model : DamperModel, optional
        The damper model to invert, one that offers an inverse; default
        ``ChoiPolynomialDamper()``.
    i_max : float, optional
        Largest current in A; default ``model.i_max`` (the model's inverse
        never asks for more than that).
    branch : AccelerationBranch, optional
        Branch mechanism of a two-branch model (Choi), default
        ``AccelerationBranch()``. Use the same settings as the damper block:
        the two filter states then follow the same ``v_rel`` identically.
    name : str, optional
        Block name, default ``"inverse"``.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``F_desired`` (N), ``v_rel`` (m/s) and, for a model whose
        state reads the current (``state_reads_current``, e.g. Bouc-Wen),
        ``i`` (A, connect the current flowing in the damper); output
        ``i_cmd`` (A), the nearest achievable current in [0, i_max]
        (:meth:`ChoiPolynomialDamper.current_for_force` for Choi), NaN (an
        invalid command, for :func:`mrcontrol.failsafe`) where ``F_desired``
        is NaN or infinite; the model's states.

    Raises
    ------
    TypeError
        If ``model`` is not a :class:`DamperModel`, offers no inverse, or
        ``branch`` does not apply.
    ValueError
        If ``i_max`` is not positive.
    """
    model = _model(model, branch)
    if not offers_inverse(model):
        raise TypeError(f"model {model!r} offers no inverse (current_xp): a damper_inverse "
                        "needs a model that gives the current for a force")
    i_max = model.i_max if i_max is None else positive(i_max, "i_max")
    reads_current = bool(model.state_names) and declared(model, "state_reads_current")
    inputs = ("F_desired", "v_rel", "i") if reads_current else ("F_desired", "v_rel")
    block = make_block(partial(_inverse_rate, model, name, inputs, model.i_max)
                       if model.state_names else None,
                       partial(_inverse_current, model, name, inputs, i_max),
                       inputs=inputs, outputs=["i_cmd"], states=model.state_names, name=name,
                       feedthrough={"i_cmd": ("F_desired", "v_rel")},
                       array_api=declared(model, "array_api"),
                       rebuild=partial(_renamed, partial(damper_inverse, i_max=i_max), model),
                       key=_key("inverse", model, i_max), max_step=model_max_step(model))
    return _attach(block, model)


def _inverse_rate(model, name, inputs, model_i_max, t, x, u, params):
    u = check_block_signals(name, inputs, u, t, allow=("F_desired",))
    xp = namespace(x, u)
    reads_current = len(inputs) == 3                # the state reads the current
    current = xp.clip(u[2], 0.0, model_i_max) if reads_current else 0.0 * u[1]
    return model.derivative_xp(x, u[1], current)


def _inverse_current(model, name, inputs, i_max, t, x, u, params):
    u = check_block_signals(name, inputs, u, t, allow=("F_desired",))
    xp = namespace(x, u)
    valid = xp.isfinite(u[0])
    force = xp.where(valid, u[0], 0.0)        # no NaN or inf in the arithmetic
    current = xp.clip(model.current_xp(force, u[1], x), 0.0, i_max)
    return xp.where(valid, current, np.nan)[None, ...]


def current_driver(i_max=2.0, time_constant=None, name="driver"):
    """Current driver: saturation to [0, i_max] and an optional first-order lag.

    Parameters
    ----------
    i_max : float, optional
        Largest current in A, default 2.0.
    time_constant : float, optional
        Time constant in s of the lag ``i' = (sat(i_cmd) - i) / T``; ``None``
        (default) gives a static saturation, as in the paper.
    name : str, optional
        Block name, default ``"driver"``.

    Returns
    -------
    control.NonlinearIOSystem
        Input ``i_cmd`` (A), output ``i`` (A). With a lag it has one state
        ``i`` (A), start it in [0, i_max].

    Raises
    ------
    ValueError
        If ``i_max`` or ``time_constant`` is not finite and > 0.
    """
    i_max = positive(i_max, "i_max")
    inputs = ("i_cmd",)
    hint = ("; an invalid current command reaches the driver: put mrcontrol.failsafe() "
            "before it (closed_loop(..., failsafe=mrcontrol.failsafe()))")

    rebuild = partial(current_driver, i_max, time_constant)
    if time_constant is None:
        return make_block(None, partial(_driven, name, i_max, hint), inputs=inputs,
                          outputs=["i"], name=name, feedthrough={"i": ("i_cmd",)},
                          rebuild=rebuild, key=("driver", i_max))
    tc = positive(time_constant, "time_constant")
    # a lag of time constant tc is resolved at steps up to tc (RK4 is stable to 2.8 tc)
    return make_block(partial(_driver_rate, name, i_max, hint, tc), _lagged, inputs=inputs,
                      outputs=["i"], states=["i"], name=name, feedthrough={},
                      rebuild=rebuild, key=("driver", i_max, tc), max_step=tc)


def _driven(name, i_max, hint, t, x, u, params):
    u = check_block_signals(name, ("i_cmd",), u, t, hint=hint)
    return namespace(x, u).clip(u, 0.0, i_max)


def _driver_rate(name, i_max, hint, tc, t, x, u, params):
    return (_driven(name, i_max, hint, t, x, u, params) - x) / tc


def _lagged(t, x, u, params):
    return 1.0 * x

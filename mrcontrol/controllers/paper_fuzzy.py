"""The source paper's fuzzy controller (Mamdani, 2 inputs x 5 labels, 7 output labels).

The paper (Section IV, Table 2) fixes the structure: inputs sprung-mass
velocity ``Vs`` and relative (piston) velocity ``Vrel`` with labels
NL NS ZE PS PL, output ``C`` with labels NL NM NS ZE PS PM PL, the 25 rules of
Table 2, min for AND and implication, max aggregation and centroid
defuzzification.  It prints no membership-function breakpoints and no
scaling (Fig. 4 is a picture).  The defaults chosen here:

* every variable lives on the normalised universe ``[-1, 1]`` with evenly
  spaced triangles (:func:`mrcontrol.fuzzy.evenly_spaced_triangles`: peaks
  at -1, -0.5, 0, 0.5, 1 for the inputs and at multiples of 1/3 for C, each
  triangle's feet on its neighbours' peaks, memberships summing to one);
* the physical inputs are divided by ``vs_scale = 0.5`` m/s and
  ``vrel_scale = 1.0`` m/s, so |Vs| = 0.5 m/s and |Vrel| = 1 m/s reach the
  outer labels (faster inputs are clamped);
* ``C`` is read as the desired force on the sprung mass, positive up, of
  ``C * force_scale`` with ``force_scale = 1500`` N.

The project's domain notes report that this design lands within about 2 percentage
points of the paper's Table 3 improvements (checked by ``tests/test_paper.py`` within 3
points); it is a plausible design, not the paper's.

This module sits below the controllers (it needs only :mod:`mrcontrol.fuzzy`):
the registry's ``"fuzzy"`` controller is :func:`fuzzy_controller`.
"""

from functools import partial

import numpy as np

from ..blocks.checks import positive, sequence
from ..blocks.declaration import ParameterKeys, is_numpy, make_block, namespace
from ..fuzzy.fis import format_fis
from ..fuzzy.inference import MamdaniSystem
from ..fuzzy.rules import RuleBase
from ..fuzzy.variables import LinguisticVariable, evenly_spaced_triangles
from ._block import rebuilt

__all__ = ["PAPER_INPUT_LABELS", "PAPER_OUTPUT_LABELS", "PAPER_RULE_TABLE",
           "paper_fuzzy_system", "fuzzy_controller", "paper_controller"]

#: Labels of the inputs Vs and Vrel (paper, Table 2).
PAPER_INPUT_LABELS = ("NL", "NS", "ZE", "PS", "PL")
#: Labels of the output C.
PAPER_OUTPUT_LABELS = ("NL", "NM", "NS", "ZE", "PS", "PM", "PL")
_SCALES = ("vs_scale", "vrel_scale", "force_scale")
#: Table 2: rows Vs = NL..PL, columns Vrel = NL..PL, entries C.
PAPER_RULE_TABLE = (
    ("PL", "PM", "PS", "ZE", "ZE"),
    ("PM", "PS", "ZE", "ZE", "ZE"),
    ("PM", "PS", "ZE", "NS", "NM"),
    ("ZE", "ZE", "ZE", "NS", "NM"),
    ("ZE", "ZE", "NS", "NM", "NL"),
)


def paper_fuzzy_system(input_terms=None, output_terms=None, rule_table=PAPER_RULE_TABLE,
                       defuzzification="centroid", name="paper_flc"):
    """The paper's Mamdani system on normalised universes.

    Parameters
    ----------
    input_terms : LinguisticVariable or pair of them, optional
        Replacement input variables (named ``'Vs'`` and ``'Vrel'``, labels
        :data:`PAPER_INPUT_LABELS`).  Default: evenly spaced triangles on
        ``[-1, 1]``.
    output_terms : LinguisticVariable, optional
        Replacement output variable ``'C'``.  Default: evenly spaced triangles
        on ``[-1, 1]``.
    rule_table : 5 x 5 sequence of str, optional
        Rule table (default: the paper's Table 2).
    defuzzification : str, optional
        Default ``'centroid'`` (the paper's).
    name : str, optional
        System name.

    Returns
    -------
    MamdaniSystem
        Inputs ``Vs``, ``Vrel`` (normalised), output ``C`` in ``[-1, 1]``;
        min AND, min implication, max aggregation.

    Examples
    --------
    >>> fis = paper_fuzzy_system()
    >>> round(fis.evaluate(-1.0, -1.0), 4)   # rule 1: Vs NL and Vrel NL -> C PL
    0.8889
    """
    if input_terms is None:
        vs = evenly_spaced_triangles("Vs", (-1.0, 1.0), PAPER_INPUT_LABELS)
        vrel = evenly_spaced_triangles("Vrel", (-1.0, 1.0), PAPER_INPUT_LABELS)
    else:
        terms = sequence(input_terms, "input_terms")
        if len(terms) != 2 or not all(isinstance(v, LinguisticVariable) for v in terms):
            raise TypeError("input_terms must be a pair of LinguisticVariable (Vs, Vrel), got "
                            f"{input_terms!r}")
        vs, vrel = terms
    if output_terms is None:
        output_terms = evenly_spaced_triangles("C", (-1.0, 1.0), PAPER_OUTPUT_LABELS)
    elif not isinstance(output_terms, LinguisticVariable):
        raise TypeError(f"output_terms must be a LinguisticVariable, got {output_terms!r}")
    table = [sequence(row, "rule_table rows") for row in sequence(rule_table, "rule_table")]
    try:
        rules = RuleBase.from_table(table, vs.name, vs.labels, vrel.name, vrel.labels,
                                    output_terms.name)
    except (TypeError, ValueError) as error:
        raise type(error)(f"rule_table: {error}") from None
    return MamdaniSystem([vs, vrel], [output_terms], rules, and_method="min",
                         implication="min", aggregation="max",
                         defuzzification=defuzzification, name=name)


def _namespace(*values):
    """Namespace of the non-numpy arrays among `values` (numpy arrays mix with any)."""
    foreign = [v for v in values if not isinstance(v, (np.ndarray, np.generic))]
    return namespace(*foreign)


def fuzzy_controller(vs_scale=0.5, vrel_scale=1.0, force_scale=1500.0, system=None,
                     name="controller"):
    """The paper's fuzzy controller as a static python-control block.

    Parameters
    ----------
    vs_scale : float, optional
        Sprung-mass velocity (m/s) at which ``Vs`` reaches its outer labels
        (default 0.5): the fuzzy input is ``v_s / vs_scale``.
    vrel_scale : float, optional
        Relative velocity (m/s) at which ``Vrel`` reaches its outer labels
        (default 1.0).
    force_scale : float, optional
        Force (N) of ``C = 1`` (default 1500).
    system : MamdaniSystem, optional
        The fuzzy system (default :func:`paper_fuzzy_system`); inputs
        normalised ``(Vs, Vrel)``, one output ``C``.
    name : str, optional
        Block name (default ``'controller'``).

    Returns
    -------
    control.NonlinearIOSystem
        Static block, inputs ``v_s`` (m/s, positive up) and ``v_rel``
        (``v_s - v_us``, m/s, positive in extension), output ``F_desired`` (N),
        with direct feedthrough from both inputs.

    Raises
    ------
    TypeError
        If a scale is not a real number, or `system` is not a
        :class:`MamdaniSystem` with 2 inputs and 1 output.
    ValueError
        If a scale is not finite and > 0.

    Notes
    -----
    *Sign convention.*  ``C`` is read as the desired force on the sprung mass,
    positive up, of ``C * force_scale``.  The damper force ``F_MR`` acts as
    ``-F_MR`` on the sprung mass (paper eq. 6), so the block outputs the
    desired damper force in the ``F_MR`` convention (positive resisting
    extension)::

        F_desired = -force_scale * C(v_s / vs_scale, v_rel / vrel_scale)

    Check with rule 1: ``Vs`` NL and ``Vrel`` NL give ``C`` PL, i.e. push the
    body up while it moves down and the damper compresses; ``F_desired < 0``
    with ``v_rel < 0`` is a dissipative force the damper can deliver.

    *Parameters* ``{name}_vs_scale``, ``{name}_vrel_scale`` and
    ``{name}_force_scale`` are python-control parameters prefixed by the
    block name, so they cannot clash with other blocks' parameters inside
    ``interconnect``; they can be changed per simulation, or be arrays of one
    value per column in a batch (shape ``(N,)``).  Each must be > 0 (the
    block declares that range to the simulation engines).  A renamed block
    (``mrcontrol.blocks.renamed``) is rebuilt with keys of the new name.

    *Batches and array namespaces.*  The output function accepts ``u`` of
    shape ``(2,)`` or ``(2, N)`` and returns ``(1,)`` or ``(1, N)``.  With
    numpy arrays it uses :meth:`MamdaniSystem.evaluate` (the compiled scalar
    path for the 1-D ``u`` of python-control).  With any other array
    namespace (JAX arrays or tracers, under ``jax.jit``) it uses
    :meth:`MamdaniSystem.evaluate_array`.  On both a NaN input (a dead
    sensor) gives a NaN output, an invalid command that
    :func:`mrcontrol.failsafe` downstream replaces; the engines report a NaN
    that reaches the response with its signal and time.  Inputs beyond the
    scales are clamped.

    Examples
    --------
    >>> ctrl = fuzzy_controller()
    >>> ctrl.input_labels, ctrl.output_labels
    (['v_s', 'v_rel'], ['F_desired'])
    """
    scales = [positive(v, k) for v, k in zip((vs_scale, vrel_scale, force_scale), _SCALES)]
    fis = paper_fuzzy_system() if system is None else system
    if not isinstance(fis, MamdaniSystem) or len(fis.inputs) != 2 or len(fis.outputs) != 1:
        raise TypeError("system must be a MamdaniSystem with 2 inputs and 1 output")
    keys = ParameterKeys(name, dict(zip(_SCALES, scales)))
    return make_block(
        None, partial(_fuzzy_force, fis, keys), inputs=["v_s", "v_rel"],
        outputs=["F_desired"], name=name, params=keys,
        feedthrough={"F_desired": ("v_s", "v_rel")},
        param_ranges={s: {"low": 0.0, "low_open": True} for s in _SCALES},
        rebuild=partial(rebuilt, fuzzy_controller, {**dict(zip(_SCALES, scales)),
                                                    "system": fis}),
        key=("fuzzy_controller", format_fis(fis), fis.resolution))


def _fuzzy_force(fis, keys, t, x, u, params):
    """The block's output function (module level: the block pickles)."""
    vs, vrel, force = keys.values(params).values()
    u = np.asarray(u, dtype=float) if isinstance(u, (list, tuple)) else u
    xp = _namespace(u, vs, vrel, force)
    if not is_numpy(xp):
        c = fis.evaluate_array(u[0, ...] / vs, u[1, ...] / vrel, xp=xp)
        return xp.expand_dims(-force * c, axis=0)
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and np.ndim(vs) == np.ndim(vrel) == np.ndim(force) == 0:
        if np.isnan(u).any():           # a dead sensor: NaN out, as under JAX
            return np.array([np.nan])
        c = fis.evaluate(float(u[0]) / vs, float(u[1]) / vrel)   # compiled scalar path
        return np.array([-force * c])
    c = fis.evaluate(u[0] / vs, u[1] / vrel, nan="propagate")
    return np.expand_dims(-force * c, axis=0)


def paper_controller(**kwargs):
    """The paper's fuzzy controller with the default design of this toolbox.

    Evenly spaced triangles, ``Vs`` scaled by 0.5 m/s and ``Vrel`` by 1 m/s,
    output ``C`` in [-1, 1] read as a desired force on the body of
    ``C x 1.5 kN`` (see :func:`fuzzy_controller`).

    Parameters
    ----------
    **kwargs
        Passed to :func:`fuzzy_controller` to change the design.

    Returns
    -------
    control.NonlinearIOSystem
    """
    design = {"vs_scale": 0.5, "vrel_scale": 1.0, "force_scale": 1500.0, **kwargs}
    return fuzzy_controller(**design)

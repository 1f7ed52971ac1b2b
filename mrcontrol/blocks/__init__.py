"""How a block is written: the public block-authoring API.

A block is a :class:`control.NonlinearIOSystem`. Built with
:func:`make_block`, it also declares what the fixed-step engines need: its
direct feedthrough, that its functions are generic over the array
namespace (:func:`namespace`) and broadcast over a trailing batch axis, its
parameters' ranges, a rebuild under another name, a structural key, a step
limit. Such a block runs on every engine (python-control, numpy, JAX) and
differentiates on JAX. :class:`ParameterKeys` gives a block's parameters
the ``<block>_<name>`` keys they answer to inside an interconnect,
:func:`renamed` rebuilds a block under another name, :func:`sampled` holds
its outputs between samples (an ECU's zero-order hold).
:mod:`mrcontrol.blocks.checks` holds the argument checks every public
function of the toolbox uses (errors that name the argument and the
accepted range).
"""

from . import checks, declaration, sampling  # noqa: F401  (checks: a namespace)
from .declaration import *  # noqa: F403
from .sampling import *  # noqa: F403

__all__ = [*declaration.__all__, *[n for n in sampling.__all__ if n not in declaration.__all__]]

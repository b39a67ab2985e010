"""Inverse kinematics.

Closed form (:func:`analytic`), batched numeric (:func:`solve`) and gradient-based through
autograd (:func:`gradient`, with the loss terms in :data:`losses`).
"""

from ._analytic import analytic as analytic
from ._analytic import closed_form_family as closed_form_family
from ._gradient import gradient as gradient
from ._losses import LossTerm as LossTerm
from ._losses import ResidualTerm as ResidualTerm
from ._losses import losses as losses
from ._result import IKResult as IKResult
from ._result import IKSolutions as IKSolutions
from ._solve import solve as solve

__all__ = [
    "IKResult",
    "IKSolutions",
    "LossTerm",
    "ResidualTerm",
    "analytic",
    "closed_form_family",
    "gradient",
    "losses",
    "solve",
]

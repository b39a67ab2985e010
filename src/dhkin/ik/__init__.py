"""Inverse kinematics.

Closed form (:func:`analytic`), batched numeric (:func:`solve`) and gradient-based through
autograd (:func:`gradient`).
"""

from ._result import IKResult as IKResult
from ._result import IKSolutions as IKSolutions

__all__ = ["IKResult", "IKSolutions"]

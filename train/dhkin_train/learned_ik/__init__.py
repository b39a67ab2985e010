"""Learned IK: an MLP from target poses to joint hypotheses, trained through ``robot.fk``.

- :func:`train_ik` trains it on FK of random joints (no IK labels, no solver in the loop),
  with K hypotheses per target and a min-over-hypotheses loss (:mod:`.loss`);
- :class:`LearnedIK` holds it with its robot; ``solve`` returns an :class:`dhkin.ik.IKResult`,
  optionally refined by :func:`dhkin.ik.solve`;
- :func:`save_learned_ik` / :func:`load_learned_ik` write and read a model folder;
- :func:`export_learned_ik` writes a ``torch.export`` program (ONNX with onnx installed);
- :class:`LearnedIKController` acts in the reach envs with SB3's ``predict``;
- :func:`evaluate_ik` scores it on held-out targets.
"""

from __future__ import annotations

from .controller import LearnedIKController as LearnedIKController
from .evaluate import IKScores as IKScores
from .evaluate import evaluate_ik as evaluate_ik
from .evaluate import held_out_targets as held_out_targets
from .export import export_learned_ik as export_learned_ik
from .io import load_learned_ik as load_learned_ik
from .io import save_learned_ik as save_learned_ik
from .loss import LossWeights as LossWeights
from .loss import ik_loss as ik_loss
from .loss import sample_targets as sample_targets
from .model import IKNet as IKNet
from .model import IKNetConfig as IKNetConfig
from .solver import LearnedIK as LearnedIK
from .train import train_ik as train_ik

__all__ = [
    "IKNet",
    "IKNetConfig",
    "IKScores",
    "LearnedIK",
    "LearnedIKController",
    "LossWeights",
    "evaluate_ik",
    "export_learned_ik",
    "held_out_targets",
    "ik_loss",
    "load_learned_ik",
    "sample_targets",
    "save_learned_ik",
    "train_ik",
]

"""Export of a learned-IK network as a ``torch.export`` program (ONNX when onnx is installed).

The exported program maps target poses, float32 ``(B, 4, 4)``, to the network's joint
hypotheses ``(B, K, n)``: the target encoding, the normalisation and the tanh scaling into the
limits are folded in. Choosing a hypothesis (by FK error) and refinement stay outside, in
:meth:`~.solver.LearnedIK.solve`. Load it with ``torch.export.load(path).module()``.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import torch
from torch import nn

from ..config import ConfigError
from .model import IKNet, encode_target
from .solver import LearnedIK

__all__ = ["PoseToJoints", "export_learned_ik"]


class PoseToJoints(nn.Module):
    """Target poses (B, 4, 4) to joint hypotheses (B, K, n), float32.

    Args:
        net: The trained network.
    """

    def __init__(self, net: IKNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, T: torch.Tensor) -> torch.Tensor:
        """Hypotheses (B, K, n) of target poses T (B, 4, 4)."""
        return self.net(encode_target(T.to(torch.float32), self.net.config.target))


def export_learned_ik(model: LearnedIK, out: str | Path) -> Path:
    """Write the network of ``model`` as a ``torch.export`` program (``.pt2``) or ONNX.

    Args:
        model: The learned-IK model.
        out: The output file: ``.pt2`` (``torch.export.save``), or ``.onnx`` (needs the
            ``onnx`` package).

    Returns:
        The written path.

    Raises:
        ConfigError: For ``.onnx`` without the onnx package.
    """
    module = PoseToJoints(model.net).eval().requires_grad_(False)
    example = (torch.eye(4).expand(4, 4, 4).contiguous(),)
    dynamic = ({0: torch.export.Dim.DYNAMIC},)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".tmp-{out.name}")
    if out.suffix == ".onnx":
        if importlib.util.find_spec("onnx") is None:
            raise ConfigError(
                f"{out}: out: .onnx needs the onnx package (not installed); "
                "write a .pt2 torch.export program instead"
            )
        torch.onnx.export(module, example, str(tmp), dynamic_shapes=dynamic, dynamo=True)
    else:
        with torch.no_grad():
            program = torch.export.export(module, example, dynamic_shapes=dynamic)
        torch.export.save(program, str(tmp))
    os.replace(tmp, out)
    return out

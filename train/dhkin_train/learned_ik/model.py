"""The learned-IK network: a target pose in, K joint hypotheses inside the limits out.

A target is encoded as its position (3) m, followed for pose targets by the first two columns
of its rotation (6), a continuous encoding of SO(3) (Zhou et al., 2019) that has no jump at
±π as Euler angles or axis-angle have. The features are normalised by fixed statistics of the
training targets, fed to an MLP, and its outputs mapped into the joint limits by a scaled tanh,
``q = mid + radius · tanh(y)``: every hypothesis lies inside the limits by construction.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from typing import Literal

import torch
from torch import nn

from dhkin import DHRobot
from dhkin.errors import InputShapeError, InputValueError

__all__ = ["IKNet", "IKNetConfig", "Target", "encode_target", "joint_box"]

Target = Literal["pose", "position"]
"""What a target is: a pose (position and orientation) or a position (orientation free)."""


@dataclass(frozen=True)
class IKNetConfig:
    """Architecture of an :class:`IKNet`.

    Attributes:
        n: Joints of the robot.
        target: ``"pose"`` (9 features) or ``"position"`` (3 features).
        hypotheses: K, joint solutions per target.
        hidden: Width of the hidden layers.
        layers: Hidden layers (each Linear + SiLU).
    """

    n: int
    target: Target = "pose"
    hypotheses: int = 16
    hidden: int = 256
    layers: int = 4

    def __post_init__(self) -> None:
        if self.target not in ("pose", "position"):
            raise InputValueError(f"target: expected 'pose' or 'position', got {self.target!r}")
        for field in ("n", "hypotheses", "hidden", "layers"):
            value = getattr(self, field)
            if not (isinstance(value, int) and value >= 1):
                raise InputValueError(f"{field}: expected an integer >= 1, got {value!r}")

    @property
    def features(self) -> int:
        """Input features: 9 for poses, 3 for positions."""
        return 9 if self.target == "pose" else 3

    def to_dict(self) -> dict[str, object]:
        """The fields as a plain mapping (JSON-ready)."""
        return asdict(self)


def encode_target(T: torch.Tensor, target: Target) -> torch.Tensor:
    """Features of target poses, (..., 9) for poses or (..., 3) for positions.

    Args:
        T: Target poses (..., 4, 4); for ``target="position"`` only the position is read.
        target: ``"pose"`` or ``"position"``.

    Returns:
        ``(p, R[:, 0], R[:, 1])`` (..., 9), or ``p`` (..., 3); p in m.
    """
    if T.shape[-2:] != (4, 4):
        raise InputShapeError(f"T_goal: expected shape (..., 4, 4), got {tuple(T.shape)}")
    p = T[..., :3, 3]
    if target == "position":
        return p
    return torch.cat((p, T[..., :3, 0], T[..., :3, 1]), dim=-1)


def joint_box(robot: DHRobot) -> tuple[torch.Tensor, torch.Tensor]:
    """The box targets are drawn from and outputs mapped into, ``(lo, hi)`` (n,) float64.

    The joint limits; [-π, π] for a continuous revolute joint and [-1, 1] m for an unlimited
    prismatic one (as ``dhkin_envs``' ``JointLimits.sample_box`` and the benchmarks draw).
    """
    lim = robot.qlim.clone()
    for i, revolute in enumerate(robot.revolute):
        bound = math.pi if revolute else 1.0
        lim[i, 0] = lim[i, 0] if math.isfinite(float(lim[i, 0])) else -bound
        lim[i, 1] = lim[i, 1] if math.isfinite(float(lim[i, 1])) else bound
    return lim[:, 0].clone(), lim[:, 1].clone()


class IKNet(nn.Module):
    """MLP from target features to K joint hypotheses inside the joint box.

    Args:
        config: The architecture.
        lo: Lower joint bounds, (n,) rad or m.
        hi: Upper joint bounds, (n,).
        feature_mean: Mean of the training features, (features,).
        feature_std: Their standard deviation, (features,) (constant features get 1).

    Shapes:
        ``forward(x)``: features (..., features) -> joints (..., K, n), float32 unless the
        module was cast.
    """

    mid: torch.Tensor
    radius: torch.Tensor
    feature_mean: torch.Tensor
    feature_std: torch.Tensor

    def __init__(
        self,
        config: IKNetConfig,
        lo: torch.Tensor,
        hi: torch.Tensor,
        feature_mean: torch.Tensor | None = None,
        feature_std: torch.Tensor | None = None,
    ) -> None:
        super().__init__()
        self.config = config
        f = config.features
        mean = torch.zeros(f) if feature_mean is None else feature_mean
        std = torch.ones(f) if feature_std is None else feature_std
        if lo.shape != (config.n,) or hi.shape != (config.n,):
            raise InputShapeError(f"lo, hi: expected shape ({config.n},), got {tuple(lo.shape)}")
        if mean.shape != (f,) or std.shape != (f,):
            raise InputShapeError(f"feature_mean, feature_std: expected shape ({f},)")
        self.register_buffer("mid", (0.5 * (lo + hi)).float())
        self.register_buffer("radius", (0.5 * (hi - lo)).float())
        self.register_buffer("feature_mean", mean.float())
        self.register_buffer("feature_std", std.float())
        width = [f] + [config.hidden] * config.layers
        blocks: list[nn.Module] = []
        for a, b in itertools.pairwise(width):
            blocks += [nn.Linear(a, b), nn.SiLU()]
        self.body = nn.Sequential(*blocks)
        self.head = nn.Linear(config.hidden, config.hypotheses * config.n)
        with torch.no_grad():  # start near the middle of the box, hypotheses spread a little
            self.head.weight.mul_(0.1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Joint hypotheses (..., K, n) of target features x (..., features)."""
        z = (x.to(self.mid) - self.feature_mean) / self.feature_std
        y = self.head(self.body(z))
        y = y.unflatten(-1, (self.config.hypotheses, self.config.n))
        return self.mid + self.radius * torch.tanh(y)

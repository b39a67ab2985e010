"""Export a run's deterministic policy, normalisation folded in, as a ``torch.export`` program.

The exported program maps raw observations, float32 ``(B, obs)`` (a dict of them for goal
envs), to the actions SB3's ``predict(obs, deterministic=True)`` returns, ``(B, n)``: the
``VecNormalize`` statistics (in float64, as SB3 computes them), the actor's mean, the tanh
squashing and rescaling of SAC/TD3/TQC or the clip to the action bounds of PPO. Load it with
``torch.export.load(path).module()``. With ``onnx`` installed, a ``.onnx`` path writes ONNX.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from .config import ConfigError
from .policy import RunPolicy, load_policy

__all__ = ["DeterministicPolicy", "export_policy"]


class _Normalize(nn.Module):
    """``VecNormalize.normalize_obs`` of one observation array, in float64, cast to float32."""

    mean: torch.Tensor
    scale: torch.Tensor

    def __init__(self, mean: np.ndarray, var: np.ndarray, eps: float, clip: float) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float64))
        self.register_buffer("scale", torch.sqrt(torch.as_tensor(var, dtype=torch.float64) + eps))
        self.clip = float(clip)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = (x.to(torch.float64) - self.mean) / self.scale
        return torch.clamp(y, -self.clip, self.clip).to(torch.float32)


class DeterministicPolicy(nn.Module):
    """The deterministic policy of a :class:`~dhkin_train.policy.RunPolicy` as one module.

    Args:
        policy: The loaded run policy.
    """

    low: torch.Tensor
    high: torch.Tensor

    def __init__(self, policy: RunPolicy) -> None:
        super().__init__()
        model = policy.model
        sb3_policy = model.policy
        if getattr(sb3_policy, "use_sde", False):
            raise ConfigError(f"{policy.path}: use_sde: export supports policies without gSDE")
        self.kind = (
            "ppo"
            if hasattr(sb3_policy, "mlp_extractor")
            else ("td3" if not hasattr(sb3_policy.actor, "get_action_dist_params") else "squashed")
        )
        self.policy = sb3_policy
        low, high = model.action_space.low, model.action_space.high
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32))
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32))
        self.norm = nn.ModuleDict()
        vn = policy.normalizer
        if vn is not None and vn.norm_obs:
            if isinstance(vn.obs_rms, dict):
                for key in vn.norm_obs_keys:
                    r = vn.obs_rms[key]
                    self.norm[key] = _Normalize(r.mean, r.var, vn.epsilon, vn.clip_obs)
            else:
                r = vn.obs_rms
                self.norm["obs"] = _Normalize(r.mean, r.var, vn.epsilon, vn.clip_obs)

    def forward(self, obs: Any) -> torch.Tensor:
        """Actions (B, n) of raw observations (B, obs) (or a dict of (B, ·) arrays)."""
        if isinstance(obs, dict):
            obs = {
                k: (self.norm[k](v) if k in self.norm else v.to(torch.float32))
                for k, v in obs.items()
            }
        else:
            obs = self.norm["obs"](obs) if "obs" in self.norm else obs.to(torch.float32)
        p = self.policy
        if self.kind == "ppo":
            features = p.extract_features(obs, p.pi_features_extractor)
            action = p.action_net(p.mlp_extractor.forward_actor(features))
            return torch.maximum(torch.minimum(action, self.high), self.low)
        if self.kind == "td3":
            squashed = p.actor(obs)
        else:
            mean, _, _ = p.actor.get_action_dist_params(obs)
            squashed = torch.tanh(mean)
        return self.low + 0.5 * (squashed + 1.0) * (self.high - self.low)


def _example(space: Any, batch: int = 4) -> Any:
    import gymnasium as gym

    if isinstance(space, gym.spaces.Dict):
        return {k: _example(s, batch) for k, s in space.spaces.items()}
    shape: tuple[int, ...] = tuple(space.shape)
    return torch.zeros((batch, *shape), dtype=torch.float32)


def export_policy(run_dir: str | Path, out: str | Path, which: str = "best") -> Path:
    """Write a run's deterministic policy as a ``torch.export`` program (or ONNX).

    Args:
        run_dir: The run folder.
        out: The output file (``.pt2``; ``.onnx`` writes ONNX when ``onnx`` is installed).
        which: ``"best"`` or ``"last"`` (see :func:`~dhkin_train.load_policy`).

    Returns:
        The written path.
    """
    import importlib.util

    policy = load_policy(run_dir, which)  # type: ignore[arg-type]
    if isinstance(policy, RunPolicy):
        module: nn.Module = DeterministicPolicy(policy).eval().requires_grad_(False)
    else:  # APG: the actor holds its normalisation and is deterministic
        module = policy.actor
    example = _example(policy.observation_space)
    batch = torch.export.Dim.DYNAMIC
    if isinstance(example, dict):
        dynamic: Any = ({k: {0: batch} for k in example},)
    else:
        dynamic = ({0: batch},)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix == ".onnx":
        if importlib.util.find_spec("onnx") is None:
            raise ConfigError(
                f"{out}: --out: .onnx needs the onnx package (not installed); "
                f"write a .pt2 torch.export program instead"
            )
        torch.onnx.export(module, (example,), str(out), dynamic_shapes=dynamic, dynamo=True)
        return out
    with torch.no_grad():
        program = torch.export.export(module, (example,), dynamic_shapes=dynamic)
    tmp = out.with_name(f".tmp-{out.name}")
    torch.export.save(program, str(tmp))
    tmp.replace(out)
    return out

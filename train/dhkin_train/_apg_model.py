"""APG's networks, observation normalisation and saved model; its policy with SB3's ``predict``.

The actor is one module, raw observation in, action out: the running observation statistics
(:class:`ObsNormalizer`) are buffers inside it, so they are saved with the model, applied by
``predict`` and carried into ``dhkin export`` as they are. ``model.zip`` of an APG run is a
``torch.save`` archive (a zip file) of plain tensors and numbers, loaded with
``weights_only=True``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from torch import nn

from ._lookup import ACTIVATIONS

__all__ = ["APGModel", "APGPolicy", "Actor", "Critic", "ObsNormalizer", "mlp"]

FORMAT = "dhkin-apg-1"


class ObsNormalizer(nn.Module):
    """Running mean and variance of observations (float64 buffers), applied as ``(x - m) / s``.

    Args:
        dim: Observation length.
        enabled: False makes it the identity (``normalize`` off).
        clip: Normalised values are clipped to ± this.
        eps: Added to the variance.
    """

    mean: torch.Tensor
    var: torch.Tensor
    count: torch.Tensor

    def __init__(self, dim: int, enabled: bool = True, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.enabled, self.clip, self.eps = bool(enabled), float(clip), float(eps)
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("var", torch.ones(dim, dtype=torch.float64))
        self.register_buffer("count", torch.tensor(1e-4, dtype=torch.float64))

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge a batch (B, dim) into the statistics (Chan's parallel update, as SB3's)."""
        if not self.enabled:
            return
        x = x.detach().reshape(-1, self.mean.shape[0]).to(torch.float64)
        n = x.shape[0]
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        delta = b_mean - self.mean
        total = self.count + n
        m2 = self.var * self.count + b_var * n + delta * delta * self.count * n / total
        self.mean.copy_(self.mean + delta * n / total)
        self.var.copy_(m2 / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Normalised observations (..., dim) in ``x``'s dtype (differentiable in ``x``)."""
        if not self.enabled:
            return x
        mean = self.mean.to(x.dtype)
        scale = torch.sqrt(self.var + self.eps).to(x.dtype)
        return torch.clamp((x - mean) / scale, -self.clip, self.clip)


def mlp(n_in: int, n_out: int, spec: dict[str, Any]) -> nn.Sequential:
    """An MLP: per hidden layer Linear, LayerNorm (``layer_norm``), activation; then Linear.

    Args:
        n_in: Input width.
        n_out: Output width.
        spec: ``net_arch`` (hidden widths), ``activation_fn`` (a name in
            :data:`~dhkin_train._lookup.ACTIVATIONS`), ``layer_norm`` (bool).
    """
    layers: list[nn.Module] = []
    width = n_in
    for w in spec["net_arch"]:
        layers.append(nn.Linear(width, w))
        if spec.get("layer_norm", False):
            layers.append(nn.LayerNorm(w))
        layers.append(ACTIVATIONS[spec["activation_fn"]]())
        width = w
    layers.append(nn.Linear(width, n_out))
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """The deterministic policy: raw observations (B, obs) to actions (B, n) in (-1, 1).

    Args:
        obs_dim: Observation length.
        act_dim: Action length n.
        spec: The network (:func:`mlp`).
        normalizer: The observation normalisation (a buffer of this module).
    """

    def __init__(
        self, obs_dim: int, act_dim: int, spec: dict[str, Any], normalizer: ObsNormalizer
    ) -> None:
        super().__init__()
        self.normalizer = normalizer
        self.net = mlp(obs_dim, act_dim, spec)
        last = self.net[-1]
        assert isinstance(last, nn.Linear)
        with torch.no_grad():  # small first actions, as SHAC starts
            last.weight.mul_(0.1)
            last.bias.zero_()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Actions tanh(net(normalised obs)), (B, n)."""
        return torch.tanh(self.net(self.normalizer(obs)))


class Critic(nn.Module):
    """The value V(obs) of normalised observations, (B, obs) -> (B,)."""

    def __init__(self, obs_dim: int, spec: dict[str, Any]) -> None:
        super().__init__()
        self.net = mlp(obs_dim, 1, spec)

    def forward(self, obs_normalized: torch.Tensor) -> torch.Tensor:
        """Values (B,)."""
        return self.net(obs_normalized).squeeze(-1)


class APGModel:
    """Everything an APG run trains and saves: actor, critic, target critic, optimisers, step.

    ``num_timesteps`` and :meth:`save` are what :class:`~dhkin_train.run.RunDir` needs of a
    model to checkpoint it.

    Args:
        obs_space: The single env's observation Box.
        act_space: The single env's action Box.
        policy_kwargs: The actor's network.
        critic_kwargs: The critic's network, or None for no critic.
        normalize: ``(enabled, clip)`` of the observation normalisation.
        lr: Initial actor learning rate.
        critic_lr: Critic learning rate.
    """

    def __init__(
        self,
        obs_space: spaces.Box,
        act_space: spaces.Box,
        policy_kwargs: dict[str, Any],
        critic_kwargs: dict[str, Any] | None,
        normalize: tuple[bool, float],
        lr: float,
        critic_lr: float,
    ) -> None:
        obs_dim = int(obs_space.shape[0])
        act_dim = int(act_space.shape[0])
        self.obs_space, self.act_space = obs_space, act_space
        self.policy_kwargs = copy.deepcopy(policy_kwargs)
        self.critic_kwargs = copy.deepcopy(critic_kwargs)
        self.normalize = (bool(normalize[0]), float(normalize[1]))
        self.normalizer = ObsNormalizer(obs_dim, *self.normalize)
        self.actor = Actor(obs_dim, act_dim, self.policy_kwargs, self.normalizer)
        self.actor_opt = torch.optim.Adam(self.actor.net.parameters(), lr=lr)
        self.critic: Critic | None = None
        self.critic_target: Critic | None = None
        self.critic_opt: torch.optim.Optimizer | None = None
        if critic_kwargs is not None:
            self.critic = Critic(obs_dim, self.critic_kwargs or {})
            self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
            self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=critic_lr)
        self.num_timesteps = 0
        self.n_updates = 0

    def to(self, device: torch.device | str) -> APGModel:
        """Move the networks to ``device`` (the optimisers follow their parameters)."""
        self.actor.to(device)
        if self.critic is not None and self.critic_target is not None:
            self.critic.to(device)
            self.critic_target.to(device)
        return self

    def state(self) -> dict[str, Any]:
        """The saved form: plain tensors, numbers, strings, lists and dicts."""
        box = {
            "obs_low": torch.as_tensor(self.obs_space.low),
            "obs_high": torch.as_tensor(self.obs_space.high),
            "act_low": torch.as_tensor(self.act_space.low),
            "act_high": torch.as_tensor(self.act_space.high),
        }
        out: dict[str, Any] = {
            "format": FORMAT,
            "spaces": box,
            "policy_kwargs": self.policy_kwargs,
            "critic_kwargs": self.critic_kwargs,
            "normalize": list(self.normalize),
            "actor": self.actor.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "num_timesteps": int(self.num_timesteps),
            "n_updates": int(self.n_updates),
        }
        if self.critic is not None:
            assert self.critic_target is not None and self.critic_opt is not None
            out["critic"] = self.critic.state_dict()
            out["critic_target"] = self.critic_target.state_dict()
            out["critic_opt"] = self.critic_opt.state_dict()
        return out

    def save(self, path: str | Path) -> None:
        """Write :meth:`state` to ``path`` (``torch.save``: a zip archive)."""
        torch.save(self.state(), str(path))

    @classmethod
    def load(cls, path: str | Path, device: torch.device | str = "cpu") -> APGModel:
        """Read a model written by :meth:`save` (``weights_only``: no code is unpickled)."""
        data = torch.load(str(path), map_location="cpu", weights_only=True)
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            from .config import ConfigError

            raise ConfigError(f"{path}: model: not an APG model (expected format {FORMAT})")
        box = data["spaces"]
        obs_space = spaces.Box(box["obs_low"].numpy(), box["obs_high"].numpy(), dtype=np.float32)
        act_space = spaces.Box(box["act_low"].numpy(), box["act_high"].numpy(), dtype=np.float32)
        enabled, clip = data["normalize"]
        model = cls(
            obs_space,
            act_space,
            data["policy_kwargs"],
            data["critic_kwargs"] if "critic" in data else None,
            (bool(enabled), float(clip)),
            1e-3,
            1e-3,
        )
        model.actor.load_state_dict(data["actor"])
        model.actor_opt.load_state_dict(data["actor_opt"])
        if model.critic is not None:
            assert model.critic_target is not None and model.critic_opt is not None
            model.critic.load_state_dict(data["critic"])
            model.critic_target.load_state_dict(data["critic_target"])
            model.critic_opt.load_state_dict(data["critic_opt"])
        model.num_timesteps = int(data["num_timesteps"])
        model.n_updates = int(data["n_updates"])
        return model.to(device)


class APGPolicy:
    """An APG actor with SB3's ``predict`` (the observation normalisation is inside it).

    Attributes:
        actor: The actor (CPU, evaluation mode, no gradients).
        observation_space: The observation Box.
        action_space: The action Box.
        path: The folder the model came from (None for one still training).
    """

    def __init__(self, model: APGModel, path: Path | None) -> None:
        self.actor = copy.deepcopy(model.actor).cpu().eval().requires_grad_(False)
        self.observation_space = model.obs_space
        self.action_space = model.act_space
        self.path = path

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on raw observations (the policy is deterministic either way).

        Args:
            observation: (obs,) or (B, obs) raw observations.
            state: Recurrent state (unused).
            episode_start: Episode starts (unused).
            deterministic: Unused: the actor has no noise.

        Returns:
            ``(actions, state)``: float32 actions (B, n) or (n,) in (-1, 1).
        """
        obs = torch.as_tensor(np.asarray(observation, dtype=np.float32))
        single = obs.ndim == 1
        with torch.no_grad():
            act = self.actor(obs[None] if single else obs).numpy()
        return (act[0] if single else act), state

"""Saving and loading a learned-IK model folder: robot table, architecture, weights.

The folder holds ``robot.yaml`` (:meth:`dhkin.DHRobot.to_yaml`, read back by
:func:`dhkin.load_robot`), ``model.json`` (the :class:`~.model.IKNetConfig`, the feature
statistics, the joint box and the training facts) and ``weights.pt`` (the network's state
dict). Each file is written atomically (a temporary file, then ``os.replace``), the weights
first and ``model.json`` last, so a folder with a ``model.json`` is complete.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch

import dhkin
from dhkin.errors import DHKinError

from ..config import ConfigError
from ..run import atomic_write_text
from .model import IKNet, IKNetConfig
from .solver import LearnedIK

__all__ = ["FORMAT", "load_learned_ik", "save_learned_ik"]

FORMAT = 1
"""Version of the folder layout, stored in ``model.json``."""


def save_learned_ik(model: LearnedIK, folder: str | Path) -> Path:
    """Write ``model`` into ``folder`` (created if needed).

    Args:
        model: The learned-IK model.
        folder: The output folder.

    Returns:
        The folder's path.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "robot.yaml", model.robot.to_yaml())
    tmp = out / ".tmp-weights.pt"
    state = {k: v for k, v in model.net.state_dict().items()}
    torch.save(state, tmp)
    os.replace(tmp, out / "weights.pt")
    net = model.net
    meta = {
        "format": FORMAT,
        "config": net.config.to_dict(),
        "feature_mean": net.feature_mean.tolist(),
        "feature_std": net.feature_std.tolist(),
        "lo": (net.mid - net.radius).tolist(),
        "hi": (net.mid + net.radius).tolist(),
        "info": model.info,
    }
    atomic_write_text(out / "model.json", json.dumps(meta, indent=2) + "\n")
    return out


def load_learned_ik(folder: str | Path) -> LearnedIK:
    """Load a model written by :func:`save_learned_ik`.

    Args:
        folder: The model folder.

    Returns:
        The :class:`~.solver.LearnedIK`, its network in eval mode.

    Raises:
        ConfigError: When the folder is incomplete or its files do not fit together.
    """
    path = Path(folder)
    meta_path = path / "model.json"
    if not meta_path.is_file():
        raise ConfigError(f"{path}: folder: expected a learned-IK model folder with model.json")
    try:
        meta = json.loads(meta_path.read_text())
        if meta.get("format") != FORMAT:
            raise ConfigError(f"{meta_path}: format: expected {FORMAT}, got {meta.get('format')}")
        config = IKNetConfig(**meta["config"])
        robot = dhkin.load_robot(path / "robot.yaml")
        net = IKNet(
            config,
            torch.tensor(meta["lo"]),
            torch.tensor(meta["hi"]),
            torch.tensor(meta["feature_mean"]),
            torch.tensor(meta["feature_std"]),
        )
        state = torch.load(path / "weights.pt", weights_only=True)
        net.load_state_dict(state)
    except (KeyError, TypeError, RuntimeError, json.JSONDecodeError, OSError) as err:
        raise ConfigError(
            f"{path}: model files: expected a complete learned-IK model ({err})"
        ) from err
    except DHKinError as err:
        if isinstance(err, ConfigError):
            raise
        raise ConfigError(f"{path}: model files: {err}") from err
    return LearnedIK(robot, net.eval(), meta.get("info", {}))

"""dhkin_train: training from YAML configs, evaluation against IK controllers, the ``dhkin`` CLI.

``dhkin train CONFIG.yaml`` (or :func:`train_file`; :func:`dhkin_train.train.train` for a
validated config) trains into a run folder; :func:`load_policy` gets its policy back with SB3's
``predict``; :func:`export_policy` writes it
as a ``torch.export`` program.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__all__ = [
    "ConfigError",
    "LearnedIK",
    "LearnedIKController",
    "RunDir",
    "TrainConfig",
    "export_learned_ik",
    "export_policy",
    "load_config",
    "load_learned_ik",
    "load_policy",
    "resume",
    "save_learned_ik",
    "train_file",
    "train_ik",
]

_LAZY = {
    "ConfigError": "config",
    "TrainConfig": "config",
    "load_config": "config",
    "RunDir": "run",
    "load_policy": "policy",
    "export_policy": "export",
    "train_file": "train",
    "resume": "train",
    "LearnedIK": "learned_ik",
    "LearnedIKController": "learned_ik",
    "train_ik": "learned_ik",
    "save_learned_ik": "learned_ik",
    "load_learned_ik": "learned_ik",
    "export_learned_ik": "learned_ik",
}

if TYPE_CHECKING:
    from .config import ConfigError as ConfigError
    from .config import TrainConfig as TrainConfig
    from .config import load_config as load_config
    from .export import export_policy as export_policy
    from .learned_ik import LearnedIK as LearnedIK
    from .learned_ik import LearnedIKController as LearnedIKController
    from .learned_ik import export_learned_ik as export_learned_ik
    from .learned_ik import load_learned_ik as load_learned_ik
    from .learned_ik import save_learned_ik as save_learned_ik
    from .learned_ik import train_ik as train_ik
    from .policy import load_policy as load_policy
    from .run import RunDir as RunDir
    from .train import resume as resume
    from .train import train_file as train_file


def __getattr__(name: str) -> Any:
    """Import the training stack lazily (``dhkin demo`` should not load SB3)."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

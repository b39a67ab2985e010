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
    "RunDir",
    "TrainConfig",
    "export_policy",
    "load_config",
    "load_policy",
    "resume",
    "train_file",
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
}

if TYPE_CHECKING:
    from .config import ConfigError as ConfigError
    from .config import TrainConfig as TrainConfig
    from .config import load_config as load_config
    from .export import export_policy as export_policy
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

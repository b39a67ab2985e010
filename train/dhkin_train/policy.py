"""``load_policy(run_dir)``: a trained policy back from its run folder, with SB3's ``predict``.

The policy takes raw observations, as the env returns them: the run's ``VecNormalize``
statistics are applied in evaluation mode (frozen, no reward normalisation) before the model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np

from ._apg_model import APGPolicy
from ._lookup import OFF_POLICY, algorithm_class
from .config import ConfigError
from .run import RunDir

__all__ = ["RunPolicy", "load_policy"]

Which = Literal["best", "last"]


class RunPolicy:
    """A trained SB3 model with its observation normalisation.

    Attributes:
        model: The SB3 model (on CPU).
        normalizer: The run's ``VecNormalize`` (evaluation mode), or None.
        path: The folder the model came from (None for a model still training).
    """

    def __init__(self, model: Any, normalizer: Any, path: Path | None) -> None:
        self.model, self.normalizer, self.path = model, normalizer, path

    @property
    def observation_space(self) -> Any:
        """The model's observation space."""
        return self.model.observation_space

    @property
    def action_space(self) -> Any:
        """The model's action space."""
        return self.model.action_space

    def normalize(self, observation: Any) -> Any:
        """Raw observations, (B, obs) or a dict of them, normalised as in training."""
        if self.normalizer is None:
            return observation
        return self.normalizer.normalize_obs(observation)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` on raw observations.

        Args:
            observation: (obs,) or (B, obs) raw observations (dicts of them for goal envs).
            state: Recurrent state (unused by these policies).
            episode_start: Episode starts (unused).
            deterministic: The distribution's mode instead of a sample.

        Returns:
            ``(actions, state)``: actions (B, n) or (n,) inside the action space.
        """
        obs = self.normalize(observation)
        return self.model.predict(obs, state, episode_start, deterministic)


def load_policy(run_dir: str | Path, which: Which = "best") -> RunPolicy | APGPolicy:
    """Load the trained policy of a run folder.

    Args:
        run_dir: The run folder.
        which: ``"best"`` (the best model by evaluation; the last checkpoint when the run has
            no evaluation) or ``"last"`` (the last complete checkpoint).

    Returns:
        A :class:`RunPolicy` with SB3's ``predict`` (an ``algo: apg`` run gives a
        :class:`~dhkin_train._apg_model.APGPolicy`, with the same ``predict``).

    Raises:
        ConfigError: When the folder holds no model.
    """
    import pickle

    run = RunDir(run_dir)
    algo = str(run.read_config()["algo"])
    folder: Path | None = None
    if which == "best" and (run.best_dir / "model.zip").is_file():
        folder = run.best_dir
    else:
        ck = run.latest_checkpoint()
        folder = None if ck is None else ck.path
    if which not in ("best", "last"):
        raise ConfigError(f"{run.path}: which: expected 'best' or 'last', got {which!r}")
    if folder is None:
        raise ConfigError(f"{run.path}: checkpoints: the run holds no model yet")
    if algo == "apg":
        from .apg import load_apg_policy

        return load_apg_policy(folder)
    custom: dict[str, Any] = {}
    if algo in OFF_POLICY:  # for inference: no HER env, no replay memory
        from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer

        dict_obs = run.read_config().get("replay_buffer_class") == "HerReplayBuffer"
        custom = {
            "replay_buffer_class": DictReplayBuffer if dict_obs else ReplayBuffer,
            "replay_buffer_kwargs": {},
            "buffer_size": 1,
        }
    model = algorithm_class(algo).load(folder / "model.zip", device="cpu", custom_objects=custom)
    normalizer = None
    vn = folder / "vecnormalize.pkl"
    if vn.is_file():
        with open(vn, "rb") as fh:
            normalizer = pickle.load(fh)
        normalizer.training = False
        normalizer.norm_reward = False
    return RunPolicy(model, normalizer, folder)

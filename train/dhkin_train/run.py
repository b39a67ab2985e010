"""Run folders: the resolved config, metadata, atomic checkpoints, the best model, resume state.

A run folder holds everything needed to resume, evaluate or report one run::

    RUN/
      config.yaml            the resolved config (every default written out)
      env.yaml               the env spec: id, entry point, max_episode_steps, keyword arguments
      versions.yaml          python, dhkin, torch, numpy, gymnasium, stable-baselines3, sb3-contrib
      seed.txt               the seed
      metrics.csv            one row per log dump: env steps, wall time, evaluation, losses
      tb/                    TensorBoard event files (one run, continued on resume)
      checkpoints/
        step_000004000/      model.zip, vecnormalize.pkl, replay_buffer.pkl (off-policy), state.json
        step_000008000/
      best -> best_000008000 the best model by evaluation: model.zip, vecnormalize.pkl, score.json
      resumes.jsonl          one line per resume: the checkpoint and its step count

Atomicity. A checkpoint is written into ``checkpoints/.tmp-step_N/`` and renamed to
``step_N/`` when complete (``state.json`` is its last file), so a folder under its final name is
always whole and a crash leaves only a ``.tmp-`` folder, which is never loaded and is removed on
resume. The best model is a folder ``best_N/`` written the same way; the ``best`` link is then
swapped with one ``rename``. Text files are written to a temporary name and renamed.

Crash hook (tests). With the environment variable ``DHKIN_TRAIN_CRASH_AT_CHECKPOINT=k`` the
process kills itself (SIGKILL) in the middle of writing its k-th checkpoint: after
``model.zip`` and half of the next file.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import re
import shutil
import signal
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import yaml

from .config import ConfigError

__all__ = [
    "CRASH_ENV",
    "Checkpoint",
    "RunDir",
    "atomic_write_csv",
    "atomic_write_text",
]

CRASH_ENV = "DHKIN_TRAIN_CRASH_AT_CHECKPOINT"
"""Environment variable of the mid-write crash hook (see the module docstring)."""

_STEP_DIR = re.compile(r"^step_(\d+)$")
_KEEP_CHECKPOINTS = 3


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a temporary file, fsync, then ``os.replace``."""
    tmp = path.with_name(f".tmp-{path.name}")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write dict rows as CSV atomically (:func:`atomic_write_text`).

    The header is every key of the rows in first-seen order; a row's missing cells are empty.
    """
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def versions() -> dict[str, str]:
    """Versions of python and the libraries a run depends on."""
    out = {"python": platform.python_version()}
    for dist in ("dhkin", "torch", "numpy", "gymnasium", "stable-baselines3", "sb3-contrib"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint folder.

    Attributes:
        path: The folder (``checkpoints/step_N``).
        step: Env steps at the checkpoint (``model.num_timesteps``).
        state: The contents of its ``state.json`` (``num_timesteps``, ``wall_time_s``,
            ``best``).
    """

    path: Path
    step: int
    state: dict[str, Any]

    @property
    def model(self) -> Path:
        """The SB3 model file."""
        return self.path / "model.zip"

    @property
    def vecnormalize(self) -> Path | None:
        """The ``VecNormalize`` statistics, or None when the run has none."""
        p = self.path / "vecnormalize.pkl"
        return p if p.exists() else None

    @property
    def replay_buffer(self) -> Path | None:
        """The replay buffer (off-policy runs), or None."""
        p = self.path / "replay_buffer.pkl"
        return p if p.exists() else None


class RunDir:
    """A run folder (see the module docstring for its layout).

    Args:
        path: The folder.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._checkpoints_written = 0

    # --- layout -------------------------------------------------------------------------------
    @property
    def config_file(self) -> Path:
        """``config.yaml``."""
        return self.path / "config.yaml"

    @property
    def metrics_file(self) -> Path:
        """``metrics.csv``."""
        return self.path / "metrics.csv"

    @property
    def tb_dir(self) -> Path:
        """TensorBoard folder."""
        return self.path / "tb"

    @property
    def checkpoints_dir(self) -> Path:
        """Folder of the checkpoints."""
        return self.path / "checkpoints"

    @property
    def best_dir(self) -> Path:
        """The best model's folder (a link to ``best_N``)."""
        return self.path / "best"

    # --- creation -----------------------------------------------------------------------------
    @classmethod
    def create(
        cls, path: str | Path, config: Mapping[str, Any], env_spec: Mapping[str, Any]
    ) -> RunDir:
        """Make a new run folder and write its config and metadata.

        Args:
            path: The folder; it must not exist or be empty.
            config: The resolved config (``TrainConfig.to_dict()``).
            env_spec: The env's spec and keyword arguments.

        Returns:
            The run folder.

        Raises:
            ConfigError: When the folder exists and is not empty (use ``--resume``).
        """
        run = cls(path)
        if run.path.exists() and any(run.path.iterdir()):
            raise ConfigError(
                f"{run.path}: run_dir: exists and is not empty (resume it with "
                f"--resume, or pick another --run-dir)"
            )
        run.path.mkdir(parents=True, exist_ok=True)
        run.checkpoints_dir.mkdir()
        run.tb_dir.mkdir()
        atomic_write_text(run.config_file, yaml.safe_dump(dict(config), sort_keys=False))
        atomic_write_text(run.path / "env.yaml", yaml.safe_dump(dict(env_spec), sort_keys=False))
        atomic_write_text(run.path / "versions.yaml", yaml.safe_dump(versions(), sort_keys=False))
        atomic_write_text(run.path / "seed.txt", f"{config['seed']}\n")
        return run

    def read_config(self) -> dict[str, Any]:
        """The resolved config saved in the run."""
        if not self.config_file.is_file():
            raise ConfigError(f"{self.config_file}: run_dir: not a run folder (no config.yaml)")
        data = yaml.safe_load(self.config_file.read_text())
        if not isinstance(data, dict):
            raise ConfigError(f"{self.config_file}: <top level>: expected a mapping")
        return data

    # --- checkpoints --------------------------------------------------------------------------
    def checkpoints(self) -> list[Checkpoint]:
        """The complete checkpoints, oldest first (``.tmp-`` folders are never listed)."""
        out: list[Checkpoint] = []
        if not self.checkpoints_dir.is_dir():
            return out
        for child in self.checkpoints_dir.iterdir():
            m = _STEP_DIR.match(child.name)
            state_file = child / "state.json"
            if m and state_file.is_file():
                out.append(Checkpoint(child, int(m.group(1)), json.loads(state_file.read_text())))
        return sorted(out, key=lambda c: c.step)

    def latest_checkpoint(self) -> Checkpoint | None:
        """The last complete checkpoint, or None."""
        cks = self.checkpoints()
        return cks[-1] if cks else None

    def remove_partial(self) -> list[Path]:
        """Delete the ``.tmp-`` leftovers of interrupted writes; returns what was removed."""
        removed = []
        for parent in (self.checkpoints_dir, self.path):
            if not parent.is_dir():
                continue
            for child in parent.iterdir():
                if child.name.startswith(".tmp-"):
                    if child.is_dir() and not child.is_symlink():
                        shutil.rmtree(child)
                    else:
                        child.unlink()
                    removed.append(child)
        return removed

    def _crash_here(self) -> bool:
        want = os.environ.get(CRASH_ENV)
        return want is not None and want.strip() == str(self._checkpoints_written)

    def save_checkpoint(self, model: Any, venv: Any, state: Mapping[str, Any]) -> Checkpoint:
        """Write a checkpoint atomically (a ``.tmp-`` folder renamed when complete).

        Args:
            model: The SB3 model.
            venv: Its env (``VecNormalize`` statistics are saved when it is one).
            state: Resume state (``num_timesteps``, ``wall_time_s``, ``best`` ...), saved last
                as ``state.json``.

        Returns:
            The new checkpoint.
        """
        from stable_baselines3.common.vec_env import VecNormalize

        self._checkpoints_written += 1
        step = int(model.num_timesteps)
        name = f"step_{step:09d}"
        final = self.checkpoints_dir / name
        tmp = self.checkpoints_dir / f".tmp-{name}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir(parents=True)
        model.save(tmp / "model.zip")
        if self._crash_here():
            _die_mid_write(tmp / "replay_buffer.pkl")
        if isinstance(venv, VecNormalize):
            venv.save(str(tmp / "vecnormalize.pkl"))
        if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
            model.save_replay_buffer(tmp / "replay_buffer.pkl")
        with open(tmp / "state.json", "w") as fh:
            json.dump(dict(state), fh, indent=1)
            fh.flush()
            os.fsync(fh.fileno())
        _fsync_dir(tmp)
        if final.exists():  # the same step saved again (the final save after a periodic one)
            shutil.rmtree(final)
        os.rename(tmp, final)
        _fsync_dir(self.checkpoints_dir)
        for old in self.checkpoints()[:-_KEEP_CHECKPOINTS]:
            shutil.rmtree(old.path)
        return Checkpoint(final, step, dict(state))

    # --- best model ---------------------------------------------------------------------------
    def best_score(self) -> dict[str, Any] | None:
        """The saved best model's score (``success_rate``, ``mean_return``, ``num_timesteps``)."""
        f = self.best_dir / "score.json"
        return json.loads(f.read_text()) if f.is_file() else None

    def save_best(self, model: Any, venv: Any, score: Mapping[str, Any]) -> None:
        """Save the best model with its score beside it, then swap the ``best`` link atomically."""
        from stable_baselines3.common.vec_env import VecNormalize

        name = f"best_{int(model.num_timesteps):09d}"
        tmp = self.path / f".tmp-{name}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
        model.save(tmp / "model.zip")
        if isinstance(venv, VecNormalize):
            venv.save(str(tmp / "vecnormalize.pkl"))
        (tmp / "score.json").write_text(json.dumps(dict(score), indent=1))
        _fsync_dir(tmp)
        target = self.path / name
        if target.exists():
            shutil.rmtree(target)
        os.rename(tmp, target)
        old = os.readlink(self.best_dir) if self.best_dir.is_symlink() else None
        link_tmp = self.path / ".tmp-best-link"
        if link_tmp.is_symlink() or link_tmp.exists():
            link_tmp.unlink()
        os.symlink(name, link_tmp)
        os.replace(link_tmp, self.best_dir)
        _fsync_dir(self.path)
        if old is not None and old != name:
            shutil.rmtree(self.path / old, ignore_errors=True)

    # --- metrics and resumes ------------------------------------------------------------------
    def truncate_metrics(self, step: int) -> None:
        """Keep the rows of ``metrics.csv`` up to ``step`` env steps (the resumed checkpoint's)."""
        if not self.metrics_file.is_file():
            return
        text = self.metrics_file.read_text()
        lines = text.splitlines(keepends=True)
        if not lines:
            return
        header = lines[0] if lines[0].endswith("\n") else lines[0] + "\n"
        keep = [header]
        for line in lines[1:]:
            if not line.endswith("\n"):
                break  # a row cut by the crash
            row = next(csv.reader(io.StringIO(line)))
            if row and row[0] and int(float(row[0])) <= step:
                keep.append(line)
        atomic_write_text(self.metrics_file, "".join(keep))

    def record_resume(self, checkpoint: Checkpoint) -> None:
        """Append the resume to ``resumes.jsonl``."""
        entry = {
            "checkpoint": checkpoint.path.name,
            "num_timesteps": checkpoint.step,
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        with open(self.path / "resumes.jsonl", "a") as fh:
            fh.write(json.dumps(entry) + "\n")

    def resumes(self) -> list[dict[str, Any]]:
        """The recorded resumes, in order."""
        f = self.path / "resumes.jsonl"
        if not f.is_file():
            return []
        return [json.loads(line) for line in f.read_text().splitlines() if line.strip()]


def _die_mid_write(path: Path) -> None:
    """The crash hook: write half a file, then SIGKILL this process."""
    with open(path, "wb") as fh:
        fh.write(b"\x80\x04partial")
        fh.flush()
        os.fsync(fh.fileno())
    sys.stdout.flush()
    sys.stderr.flush()
    os.kill(os.getpid(), signal.SIGKILL)

"""Env throughput: dhkin's reach envs against Gymnasium's MuJoCo Reacher-v5, in one process.

Every env is built with ``gym.make`` (so the checker, order and time-limit wrappers are
included), stepped with random actions sampled beforehand from its own action space, and reset
when an episode ends (the resets are part of the time, as in any rollout). The contenders are
timed in turn (``_timing.interleaved``), and each ratio is the median over repeats of the
per-repeat ratio against Reacher, so the drift of a shared machine cancels.

Target (issue 11): PlanarReach at least 0.5x Reacher's steps/s. PumaReach (and Grind, where
registered) are reported.

Run: ``.venv/bin/python benchmarks/envs.py`` (``--quick`` for fewer repeats). Reacher needs
the ``bench`` extra (mujoco) and Gymnasium's MuJoCo dependencies; without them the table says
why and still reports dhkin's rates.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch

import dhkin_envs
from _timing import interleaved, paired_ratio

BLOCK = 200  # steps per timed call
PEER = "Reacher-v5"


def stepper(env_id: str, **kwargs: Any) -> Callable[[], None]:
    """One timed call: BLOCK steps of random actions (resetting at episode ends)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(BLOCK)]

    def run() -> None:
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    repeats = 5 if args.quick else 15
    contenders: dict[str, Callable[[], None]] = {}
    peer_note = ""
    try:
        contenders[PEER] = stepper(PEER)
    except Exception as exc:  # mujoco or Gymnasium's MuJoCo extras missing
        peer_note = f"{PEER} unavailable ({type(exc).__name__}: {exc})"
    contenders["dhkin/PlanarReach-v0"] = stepper("dhkin/PlanarReach-v0")
    contenders["dhkin/PumaReach-v0"] = stepper("dhkin/PumaReach-v0")
    contenders["dhkin/PumaReach-v0 orientation"] = stepper("dhkin/PumaReach-v0", orientation=True)
    contenders["dhkin/PlanarReachGoal-v0"] = stepper("dhkin/PlanarReachGoal-v0")
    if "dhkin/Grind-v0" in gym.registry:  # registered with the Grind env
        contenders["dhkin/Grind-v0"] = stepper("dhkin/Grind-v0")
    samples = interleaved(contenders, repeats, min_time=0.1)
    per_step = {k: [s / BLOCK for s in v] for k, v in samples.items()}

    print("single env through gym.make, random actions; batch 1, float64 state / float32 obs")
    print(
        f"torch threads {torch.get_num_threads()}, numpy {np.__version__}, "
        f"gymnasium {gym.__version__}, dhkin_envs {len(dhkin_envs.ENV_IDS)} ids; "
        f"medians of {repeats} repeats"
    )
    header = f"{'env':34s} {'steps/s':>10s} {'us/step':>9s} {'x ' + PEER:>14s}"
    print(header)
    print("-" * len(header))
    for name, times in per_step.items():
        med = statistics.median(times)
        ratio = ""
        if PEER in per_step and name != PEER:
            ratio = f"{paired_ratio(per_step[PEER], times):.2f}"
        print(f"{name:34s} {1.0 / med:10.0f} {med * 1e6:9.1f} {ratio:>14s}")
    if peer_note:
        print(peer_note)
    elif "dhkin/PlanarReach-v0" in per_step:
        r = paired_ratio(per_step[PEER], per_step["dhkin/PlanarReach-v0"])
        verdict = "met" if r >= 0.5 else "MISSED"
        print(f"PlanarReach / {PEER} steps/s: {r:.2f} (target >= 0.5): {verdict}")


if __name__ == "__main__":
    main()

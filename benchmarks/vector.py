"""Vector-env throughput: dhkin's torch vector envs against MuJoCo Reacher-v5, in one process.

Part 1, env steps per second. Each contender is stepped with random actions in blocks (resets
included, as in any rollout) and timed in turn with the others (``_timing.interleaved``); each
ratio is the median over repeats of the per-repeat ratio against the peer, so a shared
machine's drift cancels.

- peer: ``gym.make_vec("Reacher-v5", num_envs=64, vectorization_mode="sync")``, actions from
  its action space;
- ``dhkin/<Env>`` at N copies through ``gym.make_vec`` (the spec's vector entry point), float32,
  torch outputs, actions ``torch.rand(N, n) * 2 - 1`` drawn each step ("vector");
- the same through :class:`dhkin_envs.sb3.SB3VecEnv` (``SAME_STEP``, NumPy actions from
  ``np.random``, NumPy outputs and per-copy info dicts) ("sb3").

Part 2, training throughput: env steps per second inside SB3 PPO's ``learn`` (rollouts and
updates, the same PPO settings for all), with the adapter at 64 and 1,024 copies, against
Reacher-v5 in ``DummyVecEnv`` at 64.

Target (issue 12): PlanarReach's vector env at 4,096 copies at least 50x Reacher's 64-copy
rate (about 1 M steps/s).

Grind is stepped holding still (zero actions, no time limit), since its resets (a workpiece
drawn and checked with IK along the path, tens of ms per episode) would be all that is timed;
its reset cost per episode is printed apart, and it is left out of part 2.

Run: ``PYTHONPATH=src:envs python benchmarks/vector.py`` (``--quick`` for fewer sizes and
repeats, ``--no-ppo`` to skip part 2, ``--device cuda`` for the GPU path, ``--threads``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode

import dhkin_envs
from _timing import interleaved, paired_ratio
from dhkin_envs.sb3 import SB3VecEnv

PEER = "Reacher-v5"
PEER_N = 64
BLOCK = 20  # steps per timed call


def peer_stepper() -> Callable[[], None]:
    """Reacher-v5, 64 copies, Gymnasium's sync vector env, random actions."""
    envs = gym.make_vec(PEER, num_envs=PEER_N, vectorization_mode="sync")
    envs.reset(seed=0)
    envs.action_space.seed(0)

    def run() -> None:
        for _ in range(BLOCK):
            envs.step(envs.action_space.sample())

    return run


def vector_stepper(env_id: str, n: int, device: str, hold: bool = False) -> Callable[[], None]:
    """The torch vector env, torch outputs, no adapter.

    ``hold``: zero actions and no time limit, so no episode ends (Grind: its resets draw a
    workpiece each, checked with IK along the path, and would be all that is timed).
    """
    extra: dict[str, Any] = {"max_episode_steps": 10**9} if hold else {}
    envs = gym.make_vec(env_id, num_envs=n, device=device, **extra)
    envs.reset(seed=0)
    dim = envs.single_action_space.shape[0]
    gen = torch.Generator(device=device).manual_seed(0)

    def run() -> None:
        for _ in range(BLOCK):
            if hold:
                envs.step(torch.zeros(n, dim, device=device))
            else:
                envs.step(torch.rand(n, dim, device=device, generator=gen) * 2 - 1)
        if device != "cpu":
            torch.cuda.synchronize()

    return run


def reset_cost(env_id: str, n: int) -> float:
    """Seconds per episode of one reset of n copies."""
    envs = gym.make_vec(env_id, num_envs=n)
    t0 = time.perf_counter()
    envs.reset(seed=0)
    return (time.perf_counter() - t0) / n


def sb3_stepper(env_id: str, n: int, device: str) -> Callable[[], None]:
    """The same through SB3VecEnv (SAME_STEP, NumPy in and out, per-copy info dicts)."""
    envs = SB3VecEnv(
        gym.make_vec(env_id, num_envs=n, device=device, autoreset_mode=AutoresetMode.SAME_STEP)
    )
    envs.seed(0)
    envs.reset()
    dim = envs.action_space.shape[0]
    rng = np.random.default_rng(0)

    def run() -> None:
        for _ in range(BLOCK):
            envs.step(rng.uniform(-1.0, 1.0, (n, dim)).astype(np.float32))

    return run


def ppo_rate(make_env: Callable[[], Any], n: int, iterations: int) -> float:
    """Env steps per second of PPO.learn over ``iterations`` rollouts (after one warm-up)."""
    from stable_baselines3 import PPO

    env = make_env()
    model = PPO(
        "MlpPolicy", env, n_steps=32, batch_size=512, n_epochs=4, seed=0, device="cpu", verbose=0
    )
    model.learn(32 * n)  # warm-up rollout and update
    t0 = time.perf_counter()
    model.learn(32 * n * iterations, reset_num_timesteps=False)
    return 32 * n * iterations / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer sizes and repeats")
    parser.add_argument("--no-ppo", action="store_true", help="skip the training throughput")
    parser.add_argument("--device", default="cpu", help="torch device of the vector envs")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    repeats = 5 if args.quick else 9
    sizes = [1, 64, 4096, 16384] if args.quick else [1, 64, 1024, 4096, 16384]
    ids = ["dhkin/PlanarReach-v0", "dhkin/PumaReach-v0"]
    if "dhkin/Grind-v0" in dhkin_envs.ENV_IDS:
        ids.append("dhkin/Grind-v0")

    contenders: dict[str, Callable[[], None]] = {}
    copies: dict[str, int] = {}
    peer_note = ""
    try:
        contenders[PEER] = peer_stepper()
        copies[PEER] = PEER_N
    except Exception as exc:  # mujoco or Gymnasium's MuJoCo extras missing
        peer_note = f"{PEER} unavailable ({type(exc).__name__}: {exc})"
    for env_id in ids:
        grind = env_id == "dhkin/Grind-v0"
        for n in [1, 64, 256] if grind else sizes:
            name = env_id.removeprefix("dhkin/").removesuffix("-v0")
            label = f"{name} {'hold' if grind else 'vector'} N={n}"
            contenders[label] = vector_stepper(env_id, n, args.device, hold=grind)
            copies[label] = n
            if n in (64, 4096) and not grind:
                contenders[f"{name} sb3 N={n}"] = sb3_stepper(env_id, n, args.device)
                copies[f"{name} sb3 N={n}"] = n
    samples = interleaved(contenders, repeats, min_time=0.1)
    per_step = {k: [s / BLOCK for s in v] for k, v in samples.items()}

    print("Part 1: env steps/s, random actions, float32; vector = torch outputs, no adapter;")
    print("sb3 = through SB3VecEnv (SAME_STEP, NumPy, info dicts)")
    print(
        f"device {args.device}, torch threads {torch.get_num_threads()}, torch "
        f"{torch.__version__}, gymnasium {gym.__version__}; medians of {repeats} repeats; "
        f"{PEER}: {PEER_N}-copy sync vector env"
    )
    header = (
        f"{'contender':26s} {'copies':>7s} {'steps/s':>12s} {'us/batch step':>14s} {'x peer':>8s}"
    )
    print(header)
    print("-" * len(header))
    for name, times in per_step.items():
        med = statistics.median(times)
        n = copies[name]
        ratio = ""
        if PEER in per_step and name != PEER:
            # steps/s ratio: (n / t) / (PEER_N / t_peer)
            ratio = f"{paired_ratio(per_step[PEER], times) * n / PEER_N:.1f}"
        print(f"{name:26s} {n:7d} {n / med:12.0f} {med * 1e6:14.1f} {ratio:>8s}")
    if peer_note:
        print(peer_note)
    elif "PlanarReach vector N=4096" in per_step:
        r = paired_ratio(per_step[PEER], per_step["PlanarReach vector N=4096"]) * 4096 / PEER_N
        verdict = "met" if r >= 50 else "MISSED"
        print(
            f"PlanarReach vector N=4096 / {PEER} x{PEER_N} steps/s: {r:.1f} "
            f"(target >= 50): {verdict}"
        )
    if "dhkin/Grind-v0" in ids:
        per_reset = reset_cost("dhkin/Grind-v0", 16)
        print(
            "Grind hold = zero actions, no episode ends (stepping only); a Grind reset draws a "
            f"workpiece checked with IK along its path: {per_reset * 1e3:.0f}"
            " ms per episode (16 at once), so random-action Grind rates are set by its resets"
        )
    if args.device == "cpu":
        print("GPU path: no GPU on this machine (run with --device cuda where one is lent)")

    if args.no_ppo:
        return
    from stable_baselines3.common.vec_env import DummyVecEnv

    iterations = 2 if args.quick else 3
    same = AutoresetMode.SAME_STEP
    runs: dict[str, tuple[Callable[[], Any], int]] = {}
    try:
        gym.make(PEER).close()
        runs[f"{PEER} DummyVecEnv"] = (
            lambda: DummyVecEnv([lambda: gym.make(PEER) for _ in range(64)]),
            64,
        )
    except Exception as exc:
        print(f"{PEER} unavailable for PPO ({type(exc).__name__})")
    for env_id in ids:
        if env_id == "dhkin/Grind-v0":
            continue  # its resets dominate (above)
        name = env_id.removeprefix("dhkin/").removesuffix("-v0")
        for n in (64, 1024):

            def make(env_id: str = env_id, n: int = n) -> Any:
                return SB3VecEnv(
                    gym.make_vec(env_id, num_envs=n, autoreset_mode=same, device=args.device)
                )

            runs[f"{name} SB3VecEnv N={n}"] = (make, n)
    print()
    print(
        "Part 2: PPO.learn env steps/s (rollouts + updates; MlpPolicy, n_steps=32, "
        f"batch_size=512, n_epochs=4, policy on cpu; {iterations} rollouts after a warm-up)"
    )
    header = f"{'env':30s} {'copies':>7s} {'steps/s':>10s} {'x peer':>8s}"
    print(header)
    print("-" * len(header))
    rates = {name: ppo_rate(mk, n, iterations) for name, (mk, n) in runs.items()}
    peer_rate = rates.get(f"{PEER} DummyVecEnv")
    for name, rate in rates.items():
        n = runs[name][1]
        ratio = f"{rate / peer_rate:.1f}" if peer_rate and not name.startswith(PEER) else ""
        print(f"{name:30s} {n:7d} {rate:10.0f} {ratio:>8s}")


if __name__ == "__main__":
    main()

"""The main job's demo.

PUMA 560 forward kinematics at its named configurations, and the time of one batch of 100,000
configurations.
"""

from __future__ import annotations

import math
import statistics
import time

import torch

import dhkin


def run(robot_name: str = "puma560", batch: int = 100_000, repeats: int = 7) -> None:
    """Print the FK of a built-in robot at its named configurations and time one large batch.

    Args:
        robot_name: Built-in robot name or path to a YAML table.
        batch: Number of configurations in the timed batch.
        repeats: Timed repeats; the median is printed.
    """
    robot = dhkin.load_robot(robot_name)
    torch.set_printoptions(precision=4, sci_mode=False)
    print(f"{robot!r}")
    for name in robot.configs:
        q = robot.config(name)
        T = robot.fk(q)
        deg = ", ".join(f"{math.degrees(v):.1f}" for v in q.tolist())
        print(f"\n{name}: q = [{deg}] deg\nT =\n{T}")
    lim = robot.qlim.clamp(-math.pi, math.pi)
    g = torch.Generator().manual_seed(0)
    for dtype in (torch.float32, torch.float64):
        u = torch.rand(batch, robot.n, generator=g, dtype=torch.float64)
        q = (lim[:, 0] + u * (lim[:, 1] - lim[:, 0])).to(dtype)
        robot.fk(q)  # warm-up
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            robot.fk(q)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(
            f"\nfk of {batch:,} configurations ({dtype}, {torch.get_num_threads()} threads): "
            f"median {med * 1e3:.2f} ms = {med / batch * 1e9:.0f} ns per configuration"
        )


if __name__ == "__main__":
    run()

"""Jacobian speed of dhkin against its peers, measured in one process.

Peers (DESIGN.md §5): pytorch-kinematics' ``chain.jacobian(q)`` on the URDF that
``robot.to_urdf()`` writes, and Robotics Toolbox's ``jacob0`` on the same D-H table (a
per-configuration loop over at most 200 configurations, extrapolated to the batch). Every peer's
Jacobian is checked against dhkin's before it is timed.

The contenders of one row are timed interleaved (one group of calls each, in turn, per repeat),
so that a machine shared with other work loads them alike; the table shows the median over the
repeats (``--stat min`` for the minimum, the better estimate of the unloaded cost).

Run: ``.venv/bin/python benchmarks/jacobian.py`` (``--quick`` for fewer repeats, ``--threads N``
to set torch's intra-op threads). Needs the ``dev`` extra (roboticstoolbox-python).
"""

from __future__ import annotations

import argparse
import statistics
import warnings
from functools import partial
from typing import Any

import numpy as np
import torch

import dhkin
from _robots import random_q, rtb_robot
from _timing import interleaved, ns

warnings.filterwarnings("ignore")


def jacobian_backward(robot: dhkin.DHRobot, q: torch.Tensor) -> None:
    """Jacobian and the backward pass of its sum, in q."""
    qg = q.detach().requires_grad_()
    robot.jacobian(qg).sum().backward()


def rtb_loop(robot: Any, q: np.ndarray) -> list[np.ndarray]:
    """rtb's jacob0, one configuration at a time."""
    return [robot.jacob0(v) for v in q]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--threads", type=int, default=None, help="torch.set_num_threads")
    parser.add_argument("--stat", choices=["median", "min"], default="median")
    args = parser.parse_args()
    repeats = 3 if args.quick else 7
    if args.threads:
        torch.set_num_threads(args.threads)
    stat = statistics.median if args.stat == "median" else min

    import pytorch_kinematics as pk

    robot = dhkin.load_robot("puma560")
    chain = robot.to_pk()
    rtb_peer = rtb_robot(robot)
    print(f"PUMA 560 ({robot.name}), torch {torch.__version__}, threads={torch.get_num_threads()},")
    print(f"pytorch-kinematics {getattr(pk, '__version__', '')}, device=cpu")
    hdr = (
        f"{'batch':>7} {'dtype':>7} | {'dhkin J':>9} {'J tool':>9} {'J/fk':>5} {'J+bwd':>9} | "
        f"{'pk':>10} {'pk/dhkin':>9} | {'rtb jacob0':>10} {'rtb/dhkin':>9}"
    )
    print(f"ns per configuration ({args.stat} of {repeats}); ratios > 1 mean dhkin is faster")
    print(hdr)
    print("-" * len(hdr))
    for B in (1, 1_000, 100_000):
        for dtype in (torch.float32, torch.float64):
            q = random_q(robot, B, seed=B, dtype=dtype)
            ch = chain.to(dtype=dtype)
            J = robot.jacobian(q)
            tol = 1e-4 if dtype == torch.float32 else 1e-6  # pk parses URDF origins in float32
            assert float((ch.jacobian(q) - J).abs().max()) < tol
            k = min(B, 200)
            qk = q[:k].double().numpy()
            ref = np.stack([rtb_peer.jacob0(v) for v in qk])
            assert float(np.abs(ref - J[:k].double().numpy()).max()) < tol
            s = interleaved(
                {
                    "J": partial(robot.jacobian, q),
                    "pk": partial(ch.jacobian, q),
                    "Jt": partial(robot.jacobian, q, frame="tool"),
                    "fk": partial(robot.fk, q),
                    "bwd": partial(jacobian_backward, robot, q),
                },
                repeats,
            )
            t = {name: stat(v) for name, v in s.items()}
            t_rtb = stat(interleaved({"rtb": partial(rtb_loop, rtb_peer, qk)}, 3)["rtb"]) / k * B
            print(
                f"{B:>7} {str(dtype)[6:]:>7} | {ns(t['J'], B):>9.1f} {ns(t['Jt'], B):>9.1f} "
                f"{t['J'] / t['fk']:>5.2f} {ns(t['bwd'], B):>9.1f} | "
                f"{ns(t['pk'], B):>10.1f} {t['pk'] / t['J']:>9.1f} | {ns(t_rtb, B):>10.1f} "
                f"{t_rtb / t['J']:>9.1f}"
            )


if __name__ == "__main__":
    main()

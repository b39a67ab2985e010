"""``dhkin train-ik``: train a learned-IK network, save it, and score it on held-out targets."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]

ROBOTS = ("planar2r", "planar3r", "puma560", "panda")
"""The robots ``train-ik`` offers."""


_EXAMPLE = """example:
  dhkin train-ik --robot puma560 --time-limit 240 --out runs/ik-puma560
  dhkin train-ik --robot planar2r --steps 600 --hypotheses 4 --refine 3
"""


def register(sub: Any) -> None:
    """Add the ``train-ik`` subcommand to ``sub`` (argparse's subparsers)."""
    p = sub.add_parser(
        "train-ik",
        help="train a learned-IK network through the robot's FK",
        epilog=_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--robot", required=True, choices=ROBOTS, help="the robot")
    p.add_argument("--steps", type=int, default=2000, help="optimiser steps (default 2000)")
    p.add_argument("--batch", type=int, default=256, help="targets per step (default 256)")
    p.add_argument("--hypotheses", type=int, default=16, help="joint hypotheses K (default 16)")
    p.add_argument("--hidden", type=int, default=256, help="hidden width (default 256)")
    p.add_argument("--layers", type=int, default=4, help="hidden layers (default 4)")
    p.add_argument("--lr", type=float, default=2e-3, help="peak Adam learning rate (default 2e-3)")
    p.add_argument("--out", help="model folder to write (default runs/ik-<robot>-seed<seed>)")
    p.add_argument(
        "--time-limit", type=float, help="wall-clock budget, s (stops early; the LR decays in it)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the init and the targets")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--eval-targets", type=int, default=2000, help="held-out targets scored")
    p.add_argument(
        "--refine", type=int, default=10, help="ik.solve iterations of the refined score"
    )
    p.set_defaults(handler=_train_ik)


def _train_ik(args: argparse.Namespace) -> int:
    import torch

    import dhkin
    from dhkin.errors import InputValueError

    from .learned_ik import evaluate_ik, held_out_targets, save_learned_ik, train_ik

    if args.steps < 0 or args.batch < 1 or args.hypotheses < 1 or args.eval_targets < 1:
        raise InputValueError(
            "--steps, --batch, --hypotheses, --eval-targets: expected >= 0, >= 1, >= 1, >= 1"
        )
    robot = dhkin.load_robot(args.robot)
    model = train_ik(
        robot,
        steps=args.steps,
        batch=args.batch,
        hypotheses=args.hypotheses,
        hidden=args.hidden,
        layers=args.layers,
        lr=args.lr,
        seed=args.seed,
        time_limit=args.time_limit,
        threads=args.threads,
    )
    out = save_learned_ik(model, args.out or f"runs/ik-{args.robot}-seed{args.seed}")
    print(
        f"trained {args.robot} ({model.target} targets, K={args.hypotheses}) for "
        f"{model.info['steps']} "
        f"steps of {args.batch} in {model.info['train_seconds']:.1f} s "
        f"({args.threads} thread(s)); saved to {out}"
    )
    before = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    try:
        T = held_out_targets(model, args.eval_targets)
        print(f"held-out evaluation, {args.eval_targets} targets (seeds training never drew):")
        for refine in sorted({0, max(args.refine, 0)}):
            print("  " + evaluate_ik(model, T, refine=refine).line())
    finally:
        torch.set_num_threads(before)
    return 0

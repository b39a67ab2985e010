"""FK speed of dhkin against its peers, measured in one process.

Peers (DESIGN.md §5): pytorch-kinematics on the URDF that ``robot.to_urdf()`` writes, Robotics
Toolbox's ``fkine`` on the same D-H table, and a fused numba loop as the CPU floor (one scalar
loop over the batch, parallel over all cores, no allocation inside, carrying R and p through the
3x4 recursion).

The contenders of a row are timed in turn, and each ratio is the median of per-repeat ratios
(``benchmarks/_timing.py``).

Run: ``.venv/bin/python benchmarks/fk.py`` (``--quick`` for fewer repeats). Needs the ``bench``
extra (numba) and the ``dev`` extra (roboticstoolbox-python).
"""

from __future__ import annotations

import argparse
import math
import statistics
import warnings
from collections.abc import Callable
from functools import partial

import numpy as np
import torch

import dhkin
from _robots import random_q, rtb_robot
from _timing import interleaved, ns, paired_ratio

warnings.filterwarnings("ignore")


def numba_floor() -> Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], None]:
    """The fused CPU floor: standard D-H FK, parallel over the batch, no allocation inside."""
    import numba

    @numba.njit(parallel=True, fastmath=False, cache=False)
    def fk_floor(q, d, a, alpha, out):  # type: ignore[no-untyped-def]
        B, n = q.shape
        for b in numba.prange(B):
            r00 = 1.0
            r01 = 0.0
            r02 = 0.0
            r10 = 0.0
            r11 = 1.0
            r12 = 0.0
            r20 = 0.0
            r21 = 0.0
            r22 = 1.0
            px = 0.0
            py = 0.0
            pz = 0.0
            for i in range(n):
                ct = math.cos(q[b, i])
                st = math.sin(q[b, i])
                ca = math.cos(alpha[i])
                sa = math.sin(alpha[i])
                # p += R @ (a ct, a st, d)
                lx = a[i] * ct
                ly = a[i] * st
                lz = d[i]
                px += r00 * lx + r01 * ly + r02 * lz
                py += r10 * lx + r11 * ly + r12 * lz
                pz += r20 * lx + r21 * ly + r22 * lz
                # R = R @ Rz(theta) Rx(alpha)
                m00, m01, m02 = ct, -st * ca, st * sa
                m10, m11, m12 = st, ct * ca, -ct * sa
                m21, m22 = sa, ca
                n00 = r00 * m00 + r01 * m10
                n01 = r00 * m01 + r01 * m11 + r02 * m21
                n02 = r00 * m02 + r01 * m12 + r02 * m22
                n10 = r10 * m00 + r11 * m10
                n11 = r10 * m01 + r11 * m11 + r12 * m21
                n12 = r10 * m02 + r11 * m12 + r12 * m22
                n20 = r20 * m00 + r21 * m10
                n21 = r20 * m01 + r21 * m11 + r22 * m21
                n22 = r20 * m02 + r21 * m12 + r22 * m22
                r00, r01, r02 = n00, n01, n02
                r10, r11, r12 = n10, n11, n12
                r20, r21, r22 = n20, n21, n22
            out[b, 0, 0] = r00
            out[b, 0, 1] = r01
            out[b, 0, 2] = r02
            out[b, 0, 3] = px
            out[b, 1, 0] = r10
            out[b, 1, 1] = r11
            out[b, 1, 2] = r12
            out[b, 1, 3] = py
            out[b, 2, 0] = r20
            out[b, 2, 1] = r21
            out[b, 2, 2] = r22
            out[b, 2, 3] = pz
            out[b, 3, 0] = 0.0
            out[b, 3, 1] = 0.0
            out[b, 3, 2] = 0.0
            out[b, 3, 3] = 1.0

    return fk_floor  # type: ignore[no-any-return]


def fk_backward(robot: dhkin.DHRobot, q: torch.Tensor, W: torch.Tensor | None = None) -> None:
    """FK and the backward pass of its sum (or of ``(fk(q) * W).sum()``), in q (with grad).

    The sum's upstream gradient is one value broadcast over the batch; a weighted sum, like
    any real loss, gives a dense one.
    """
    q.grad = None  # as after optimizer.zero_grad(): each backward sets the gradient
    T = robot.fk(q)
    (T.sum() if W is None else (T * W).sum()).backward()


def noop_backward(fn: type[torch.autograd.Function], q: torch.Tensor) -> None:
    """The autograd round trip of ``fn`` timed like :func:`fk_backward`."""
    q.grad = None
    fn.apply(q).sum().backward()  # type: ignore[no-untyped-call]


def pk_fk(chain: object, q: torch.Tensor) -> torch.Tensor:
    """pytorch-kinematics' tool pose as (B, 4, 4)."""
    return chain.forward_kinematics(q).get_matrix()  # type: ignore[attr-defined, no-any-return]


def rtb_loop(robot: object, q: np.ndarray) -> list[object]:
    """rtb's fkine, one configuration at a time."""
    return [robot.fkine(v) for v in q]  # type: ignore[attr-defined]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    args = parser.parse_args()
    repeats = 3 if args.quick else 7

    import pytorch_kinematics as pk

    robot = dhkin.load_robot("puma560")
    chain = robot.to_pk()
    rtb_peer = rtb_robot(robot)
    floor = numba_floor()
    table = [robot.d.numpy(), robot.a.numpy(), robot.alpha.numpy()]
    print(f"PUMA 560 ({robot.name}), torch {torch.__version__}, threads={torch.get_num_threads()},")
    print(f"pytorch-kinematics {pk.__version__ if hasattr(pk, '__version__') else ''}, device=cpu")
    hdr = (
        f"{'batch':>7} {'dtype':>7} | {'dhkin fk':>10} {'fk+bwd':>10} {'bwd/fk':>6} "
        f"{'dense':>6} | "
        f"{'numba':>9} {'dhkin/numba':>11} | {'pk':>10} {'pk/dhkin':>9} | "
        f"{'rtb':>10} {'rtb/dhkin':>9}"
    )
    print(
        f"ns per configuration (medians of {repeats}, contenders timed in turn); ratios are "
        "medians of per-repeat ratios, > 1 means dhkin is faster, except bwd/fk and dhkin/numba"
    )
    print(
        "fk+bwd: fk(q).sum().backward(); bwd/fk its time over fk's; dense: the same ratio for "
        "(fk(q) * W).sum().backward(), W random (a dense upstream gradient, as real losses give)"
    )
    print(hdr)
    print("-" * len(hdr))
    for B in (1, 1_000, 100_000):
        for dtype in (torch.float32, torch.float64):
            q = random_q(robot, B, seed=B, dtype=dtype)
            qg = q.clone().requires_grad_()
            qn = q.numpy()
            out = np.empty((B, 4, 4), dtype=qn.dtype)
            tab = [t.astype(qn.dtype) for t in table]
            ref = robot.fk(q).numpy()
            floor(qn, *tab, out)
            assert np.abs(out - ref).max() < (1e-4 if dtype == torch.float32 else 1e-10)
            ch = chain.to(dtype=dtype)
            g = torch.Generator().manual_seed(B + 1)
            W = torch.randn(B, 4, 4, generator=g, dtype=dtype)
            s = interleaved(
                {
                    "fk": partial(robot.fk, q),
                    "bwd": partial(fk_backward, robot, qg),
                    "dense": partial(fk_backward, robot, qg, W),
                    "numba": partial(floor, qn, *tab, out),
                    "pk": partial(pk_fk, ch, q),
                },
                repeats,
            )
            t = {name: statistics.median(v) for name, v in s.items()}
            k = min(B, 200)
            qk = q[:k].double().numpy()
            rtb = interleaved(
                {"fk": partial(robot.fk, q), "rtb": partial(rtb_loop, rtb_peer, qk)}, 3
            )
            t_rtb = statistics.median(rtb["rtb"]) / k * B
            rtb_ratio = paired_ratio([x / k * B for x in rtb["rtb"]], rtb["fk"])
            print(
                f"{B:>7} {str(dtype)[6:]:>7} | {ns(t['fk'], B):>10.1f} {ns(t['bwd'], B):>10.1f} "
                f"{paired_ratio(s['bwd'], s['fk']):>6.2f} "
                f"{paired_ratio(s['dense'], s['fk']):>6.2f} | "
                f"{ns(t['numba'], B):>9.1f} "
                f"{paired_ratio(s['fk'], s['numba']):>11.2f} | "
                f"{ns(t['pk'], B):>10.1f} {paired_ratio(s['pk'], s['fk']):>9.1f} | "
                f"{ns(t_rtb, B):>10.1f} {rtb_ratio:>9.1f}"
            )

    # The fixed cost of any custom-autograd FK: a Function whose forward and backward do no
    # work, timed like "fk+bwd" (apply, sum, backward, grad accumulation).
    class _Noop(torch.autograd.Function):
        @staticmethod
        def forward(ctx, q):  # type: ignore[no-untyped-def, override]
            return q.new_zeros(q.shape[0], 4, 4)

        @staticmethod
        def backward(ctx, G):  # type: ignore[no-untyped-def, override]
            return G.new_zeros(G.shape[0], robot.n)

    for B in (1, 1_000):
        q = torch.rand(B, robot.n, dtype=torch.float64)
        qg = q.clone().requires_grad_()
        s = interleaved(
            {"fk": partial(robot.fk, q), "noop": partial(noop_backward, _Noop, qg)},
            repeats,
        )
        print(
            f"autograd floor, batch {B:,} float64: an empty custom Function's apply + sum + "
            f"backward takes {statistics.median(s['noop']) * 1e6:.1f} us = "
            f"{paired_ratio(s['noop'], s['fk']):.2f}x fk "
            f"({statistics.median(s['fk']) * 1e6:.1f} us)"
        )

    # Parameters that carry grad or batch dimensions take the general path.
    B = 100_000
    q = random_q(robot, B, seed=1, dtype=torch.float32)
    d_grad = robot.replace(d=robot.d.float().requires_grad_())
    d_batch = robot.replace(d=robot.d.float().expand(B, robot.n).clone())
    s = interleaved(
        {
            "plain": partial(robot.fk, q),
            "grad": partial(d_grad.fk, q),
            "batch": partial(d_batch.fk, q),
        },
        repeats,
    )
    print(
        f"\nbatch {B:,} float32: parameters with requires_grad "
        f"{paired_ratio(s['grad'], s['plain']):.2f}x, batched (B, n) parameters "
        f"{paired_ratio(s['batch'], s['plain']):.2f}x the time of plain-number parameters"
    )


if __name__ == "__main__":
    main()

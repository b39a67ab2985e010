"""torch's intra-op thread count, set for a block and restored after it.

The kernels of small batched problems (IK of a few hundred targets, a controller's step, an MLP
on a batch of observations) are too small to split: on shared cores a thread team costs far
more than it saves, so the IK solvers, the envs' controllers and the comparison run them with
one thread by default.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch

__all__ = ["torch_threads"]


@contextlib.contextmanager
def torch_threads(k: int | None) -> Iterator[None]:
    """Run the block with ``k`` torch intra-op threads, restoring the setting afterwards.

    Args:
        k: Threads (at least 1), or None to keep the current setting.
    """
    prev = torch.get_num_threads()
    if k is None or k == prev:
        yield
        return
    torch.set_num_threads(k)
    try:
        yield
    finally:
        torch.set_num_threads(prev)

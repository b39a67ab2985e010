"""Coarse-grained parallelism over the independent blocks of a large batch.

Large no-grad batches are processed in cache-sized blocks. Each block is a few dozen
elementwise kernels of a few thousand elements, which torch would parallelise one kernel at a
time: every kernel is then a synchronisation of all intra-op threads, and the kernel waits for
the slowest of them. Measured on the 2-vCPU development machine (closed-form IK of 100,000 PUMA
targets): with OpenMP's default busy-waiting, 2 intra-op threads and 1 give about the same time
(2.2-2.6 us per target); with ``OMP_WAIT_POLICY=PASSIVE``, or with the other core busy, 2
threads take 3-8 us and 1 thread stays at 2.1-2.5 us.

:func:`run_blocks` therefore runs every block with torch's intra-op threads set to 1, and hands
the blocks to :func:`block_workers` threads (the caller's among them) that take the next block
as they finish one, so that a busy core simply processes fewer blocks. The workers release the
GIL inside each kernel but hold it between kernels, so they contend for it: 2 workers on the 2
vCPUs took 3.0 us per target against 2.3 us for 1. The default is therefore half of
``torch.get_num_threads()`` (at least 1); the environment variable ``DHKIN_BLOCK_WORKERS``
overrides it.

torch's thread count belongs to each thread (OpenMP's setting), plus one default that threads
created later start from. A call sets 1 in the calling thread and in its workers, and restores
the caller's count (and with it that default) before it returns. Blocks of tensors on another
device than the CPU, and calls made from inside a block, run in the calling thread without
touching the thread count.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import torch

from ..errors import InputValueError

__all__ = ["block_workers", "run_blocks"]

_LOCK = threading.Lock()
_POOL: list[tuple[ThreadPoolExecutor, int]] = []  # the shared worker pool and its size
_LOCAL = threading.local()  # .active: this thread is running blocks


def _pool(workers: int) -> ThreadPoolExecutor:
    """The shared worker pool, grown to at least ``workers`` threads."""
    with _LOCK:
        if _POOL and _POOL[0][1] >= workers:
            return _POOL[0][0]
        if _POOL:
            _POOL.pop()[0].shutdown(wait=False)  # idle threads exit; running blocks finish
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dhkin-block")
        _POOL.append((pool, workers))
        return pool


def block_workers() -> int:
    """Threads that :func:`run_blocks` uses: ``DHKIN_BLOCK_WORKERS``, else half of torch's."""
    env = os.environ.get("DHKIN_BLOCK_WORKERS")
    if env is not None:
        try:
            value = int(env)
        except ValueError:
            value = 0
        if value < 1:
            raise InputValueError(f"DHKIN_BLOCK_WORKERS: expected a positive integer, got {env!r}")
        return value
    return max(1, torch.get_num_threads() // 2)


def run_blocks(
    fn: Callable[[int, int], object],
    total: int,
    block: int,
    device: torch.device | None = None,
) -> None:
    """Call ``fn(start, stop)`` for consecutive blocks covering ``range(total)``.

    Args:
        fn: Processes one block; it must only write its own slice of the outputs.
        total: Number of items.
        block: Items per block.
        device: Where the block's tensors live; blocks off the CPU run in the calling thread.

    Blocks run on up to :func:`block_workers` threads, each with one intra-op thread and the
    caller's grad and inference modes. After an exception in a block no further block starts,
    and the exception is raised here once the running blocks end.
    """
    starts = list(range(0, total, block))
    nested = getattr(_LOCAL, "active", False)
    if nested or (device is not None and device.type != "cpu") or len(starts) <= 1:
        for s in starts:
            fn(s, min(total, s + block))
        return
    caller = torch.get_num_threads()
    workers = min(block_workers(), len(starts))
    grad = torch.is_grad_enabled()
    inference = torch.is_inference_mode_enabled()
    lock = threading.Lock()
    queue = iter(starts)
    stop = threading.Event()

    def work() -> None:
        torch.set_num_threads(1)
        _LOCAL.active = True
        try:
            with torch.inference_mode(inference), torch.set_grad_enabled(grad):
                while not stop.is_set():
                    with lock:
                        s = next(queue, None)
                    if s is None:
                        return
                    try:
                        fn(s, min(total, s + block))
                    except BaseException:
                        stop.set()
                        raise
        finally:
            _LOCAL.active = False

    futures = [_pool(workers - 1).submit(work) for _ in range(workers - 1)] if workers > 1 else []
    try:
        work()
    finally:
        errors = [f.exception() for f in futures]  # waits for every worker
        torch.set_num_threads(caller)  # last: also restores the default of new threads
    for err in errors:
        if err is not None:
            raise err

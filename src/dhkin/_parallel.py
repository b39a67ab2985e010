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

While a call runs, ``torch.get_num_threads()`` reads 1 in every thread of the process (torch's
setting is global); it is restored when the last concurrent call ends.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import torch

from .errors import InputValueError

__all__ = ["block_workers", "run_blocks"]

_LOCK = threading.Lock()
_state = {"depth": 0, "threads": 1, "size": 0}
_POOL: ThreadPoolExecutor | None = None


def _pool(workers: int) -> ThreadPoolExecutor:
    """The shared worker pool, grown to at least ``workers`` threads (call under _LOCK)."""
    global _POOL
    if _POOL is None or _state["size"] < workers:
        _POOL = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dhkin-block")
        _state["size"] = workers
    return _POOL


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


def run_blocks(fn: Callable[[int, int], object], total: int, block: int) -> None:
    """Call ``fn(start, stop)`` for consecutive blocks covering ``range(total)``.

    Args:
        fn: Processes one block; it must only write its own slice of the outputs.
        total: Number of items.
        block: Items per block.

    Blocks run on up to :func:`block_workers` threads, with one intra-op thread each and in
    the caller's grad mode; an exception in any block is raised here after the others finish.
    """
    starts = list(range(0, total, block))
    threads = torch.get_num_threads()
    workers = min(block_workers(), len(starts))
    grad = torch.is_grad_enabled()
    lock = threading.Lock()
    queue = iter(starts)

    def work() -> None:
        with torch.set_grad_enabled(grad):
            while True:
                with lock:
                    s = next(queue, None)
                if s is None:
                    return
                fn(s, min(total, s + block))

    with _LOCK:
        if _state["depth"] == 0:
            _state["threads"] = threads
            torch.set_num_threads(1)
        _state["depth"] += 1
        pool = _pool(workers - 1) if workers > 1 else None
    try:
        futures = [pool.submit(work) for _ in range(workers - 1)] if pool is not None else []
        try:
            work()
        finally:
            errors = [f.exception() for f in futures]
        for err in errors:
            if err is not None:
                raise err
    finally:
        with _LOCK:
            _state["depth"] -= 1
            if _state["depth"] == 0:
                torch.set_num_threads(_state["threads"])

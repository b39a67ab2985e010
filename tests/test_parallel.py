"""Block-parallel runner: every block exactly once, errors raised, torch's threads restored."""

from __future__ import annotations

import threading

import pytest
import torch

import dhkin
from dhkin._parallel import block_workers, run_blocks


@pytest.mark.parametrize("workers", ["1", "2", "3"])
@pytest.mark.parametrize(("total", "block"), [(0, 4), (1, 4), (10, 3), (64, 8)])
def test_blocks_cover_the_range_once(monkeypatch, workers, total, block) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", workers)
    before = torch.get_num_threads()
    seen: list[tuple[int, int]] = []
    inner: list[int] = []
    lock = threading.Lock()

    def fn(i: int, j: int) -> None:
        with lock:
            seen.append((i, j))
            inner.append(torch.get_num_threads())

    run_blocks(fn, total, block)
    assert sorted(seen) == [(i, min(total, i + block)) for i in range(0, total, block)]
    assert all(t == 1 for t in inner)  # one intra-op thread per block
    assert torch.get_num_threads() == before


def test_error_in_a_block_is_raised_and_threads_restored(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    before = torch.get_num_threads()

    def fn(i: int, j: int) -> None:
        if i == 4:
            raise RuntimeError("block 4 failed")

    with pytest.raises(RuntimeError, match="block 4 failed"):
        run_blocks(fn, 12, 2)
    assert torch.get_num_threads() == before


def test_grad_mode_follows_the_caller(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    modes: list[bool] = []
    with torch.no_grad():
        run_blocks(lambda i, j: modes.append(torch.is_grad_enabled()), 8, 1)
    assert modes == [False] * 8


def test_bad_worker_count_names_the_variable(monkeypatch) -> None:
    for bad in ("0", "-2", "many"):
        monkeypatch.setenv("DHKIN_BLOCK_WORKERS", bad)
        with pytest.raises(dhkin.DHKinError, match="DHKIN_BLOCK_WORKERS: expected a positive"):
            block_workers()
    monkeypatch.delenv("DHKIN_BLOCK_WORKERS")
    assert block_workers() == max(1, torch.get_num_threads() // 2)


def test_parallel_analytic_equals_serial(monkeypatch) -> None:
    """The closed-form IK of a large batch gives the same answer with 1 and 2 block workers."""
    robot = dhkin.load_robot("puma560")
    g = torch.Generator().manual_seed(3)
    lim = robot.qlim
    q = lim[:, 0] + torch.rand(5000, 6, generator=g, dtype=torch.float64) * (lim[:, 1] - lim[:, 0])
    T = robot.fk(q)
    out = []
    for workers in ("1", "2"):
        monkeypatch.setenv("DHKIN_BLOCK_WORKERS", workers)
        out.append(dhkin.ik.analytic(robot, T))
    assert torch.equal(out[0].valid, out[1].valid)
    torch.testing.assert_close(out[0].q, out[1].q, equal_nan=True, atol=0, rtol=0)
    assert bool(out[0].valid.any(dim=-1).all())  # every target is reached by some branch

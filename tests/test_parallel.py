"""Block-parallel runner: every block exactly once, one intra-op thread per block, the caller's
modes and thread count kept, errors raised."""

from __future__ import annotations

import threading

import pytest
import torch

import dhkin
from dhkin._engine.parallel import block_workers, run_blocks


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
            inner.append(torch.get_num_threads())  # in whichever thread runs the block

    run_blocks(fn, total, block)
    assert sorted(seen) == [(i, min(total, i + block)) for i in range(0, total, block)]
    if len(seen) > 1:
        assert all(t == 1 for t in inner)  # one intra-op thread per block
    assert torch.get_num_threads() == before


def test_workers_really_run_blocks(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    names: set[str] = set()
    gate = threading.Barrier(2, timeout=10)

    def fn(i: int, j: int) -> None:
        names.add(threading.current_thread().name)
        if i < 2:
            gate.wait()  # the first two blocks run at the same time, in two threads

    run_blocks(fn, 8, 1)
    assert len(names) == 2


def test_error_stops_further_blocks_and_is_raised(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "1")
    before = torch.get_num_threads()
    ran: list[int] = []

    def fn(i: int, j: int) -> None:
        ran.append(i)
        if i == 4:
            raise RuntimeError("block 4 failed")

    with pytest.raises(RuntimeError, match="block 4 failed"):
        run_blocks(fn, 12, 2)
    assert ran == [0, 2, 4]
    assert torch.get_num_threads() == before
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    with pytest.raises(RuntimeError, match="block 4 failed"):
        run_blocks(fn, 40, 2)
    assert torch.get_num_threads() == before


def test_modes_follow_the_caller(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    modes: list[tuple[bool, bool]] = []

    def fn(i: int, j: int) -> None:
        modes.append((torch.is_grad_enabled(), torch.is_inference_mode_enabled()))

    with torch.no_grad():
        run_blocks(fn, 8, 1)
    assert modes == [(False, False)] * 8
    modes.clear()
    with torch.inference_mode():
        run_blocks(fn, 8, 1)
    assert modes == [(False, True)] * 8
    modes.clear()
    run_blocks(fn, 8, 1)
    assert modes == [(True, False)] * 8


def test_nested_and_concurrent_calls(monkeypatch) -> None:
    monkeypatch.setenv("DHKIN_BLOCK_WORKERS", "2")
    counts: list[int] = []
    lock = threading.Lock()

    def inner(i: int, j: int) -> None:
        with lock:
            counts.append(i)

    def outer(i: int, j: int) -> None:
        run_blocks(inner, 4, 1)  # from inside a block: serial, in this thread

    run_blocks(outer, 6, 1)
    assert len(counts) == 24
    results: dict[str, int] = {}

    def caller(name: str, threads: int) -> None:
        torch.set_num_threads(threads)
        run_blocks(inner, 16, 1)
        results[name] = torch.get_num_threads()

    main_before = torch.get_num_threads()
    ts = [threading.Thread(target=caller, args=(f"t{k}", 2)) for k in range(3)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert results == {"t0": 2, "t1": 2, "t2": 2}
    assert torch.get_num_threads() == main_before


def test_bad_worker_count_names_the_variable(monkeypatch) -> None:
    for bad in ("0", "-2", "many"):
        monkeypatch.setenv("DHKIN_BLOCK_WORKERS", bad)
        with pytest.raises(dhkin.DHKinError, match="DHKIN_BLOCK_WORKERS: expected a positive"):
            block_workers()
    monkeypatch.delenv("DHKIN_BLOCK_WORKERS")
    assert block_workers() == max(1, torch.get_num_threads() // 2)


@pytest.mark.parametrize("mode", ["grad", "inference"])
def test_parallel_analytic_equals_serial(monkeypatch, mode) -> None:
    """The closed-form IK of a large batch gives the same answer with 1 and 2 block workers."""
    robot = dhkin.load_robot("puma560")
    g = torch.Generator().manual_seed(3)
    lim = robot.qlim
    q = lim[:, 0] + torch.rand(5000, 6, generator=g, dtype=torch.float64) * (lim[:, 1] - lim[:, 0])
    T = robot.fk(q)
    out = []
    for workers in ("1", "2"):
        monkeypatch.setenv("DHKIN_BLOCK_WORKERS", workers)
        if mode == "inference":
            with torch.inference_mode():
                out.append(dhkin.ik.analytic(robot, T.clone()))
        else:
            out.append(dhkin.ik.analytic(robot, T))
    assert torch.equal(out[0].valid, out[1].valid)
    torch.testing.assert_close(out[0].q, out[1].q, equal_nan=True, atol=0, rtol=0)
    assert bool(out[0].valid.any(dim=-1).all())  # every target is reached by some branch

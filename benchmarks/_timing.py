"""Timing shared by the benchmarks: contenders timed in turn, ratios paired per repeat.

This machine's speed drifts by up to 2x within minutes. Timing contenders one after another,
each in a block of its own, lets the drift land on one of them; timing them in turn, one group
of calls each per repeat, loads them alike. A ratio is the median over repeats of the ratio
within each repeat, so that a slow spell that hits both halves of a pair cancels.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def interleaved(
    fns: dict[str, Callable[[], object]], repeats: int, min_time: float = 0.05
) -> dict[str, list[float]]:
    """Seconds per call of each function, ``repeats`` samples each, taken in turn.

    Each sample times a group of calls at least ``min_time`` long.
    """
    inner: dict[str, int] = {}
    for name, fn in fns.items():
        fn()
        t0 = time.perf_counter()
        fn()
        inner[name] = max(1, int(min_time / max(time.perf_counter() - t0, 1e-7)))
    samples: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(inner[name]):
                fn()
            samples[name].append((time.perf_counter() - t0) / inner[name])
    return samples


def paired_ratio(num: list[float], den: list[float]) -> float:
    """Median over repeats of ``num[i] / den[i]`` (samples from :func:`interleaved`)."""
    return statistics.median(a / b for a, b in zip(num, den, strict=True))


def ns(seconds: float, batch: int) -> float:
    """Nanoseconds per configuration."""
    return seconds / batch * 1e9

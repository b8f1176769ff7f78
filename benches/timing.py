"""Timing shared by the benchmarks."""

from __future__ import annotations

import time
from typing import Callable


def best_of(repeats: int, function: Callable[[], object]) -> float:
    """The shortest of `repeats` timed calls of `function`, in seconds (the least disturbed by a noisy machine)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)

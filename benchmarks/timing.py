"""Timing for the benchmarks: the best of repeated runs (the machines are shared and noisy)."""

import time


def best_of(fn, repeat):
    """(fastest wall time in s, the last result) of ``repeat`` calls of ``fn``."""
    times = []
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), result

"""The compiled event detectors of `travel`: trap windows and backward swings, one pass a row.

Every trial's X on the event grid passes through both detectors; written with NumPy and
scipy.ndimage/scipy.signal they cost a few dozen array passes and a scipy.signal import (most
of a second) per sweep. These loops do the same arithmetic and the same comparisons: the running
mean sums in `np.cumsum`'s sequential order, the window extremes and the peak search only
compare. tests/metrics/test_motion_kernel.py checks them against scipy.ndimage's filters and
scipy.signal.find_peaks.

Numba compiles this module on first use and caches the machine code next to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from undulate.metrics._fit_kernel import pairwise_sum


@njit(cache=True)
def trap_episodes(x, n, w, band):  # pragma: no cover - compiled
    """The trap episodes of X (rows, G): (row, start, stop, mean xbar, half extent of X) each.

    An episode is a maximal run of samples covered by `trap_cover`; its position is the mean of
    xbar over it (np.mean's pairwise sum: xbar is known wherever a sample is covered) and its
    extent half the range of X over it. Episodes come row by row, in time order.
    """
    xbar, covered = trap_cover(x, n, w, band)
    rows, size = x.shape
    count = 0
    for r in range(rows):
        for i in range(size):
            if covered[r, i] and (i == 0 or not covered[r, i - 1]):
                count += 1
    where = np.empty((count, 3), dtype=np.int64)
    position = np.empty(count)
    extent = np.empty(count)
    k = 0
    for r in range(rows):
        i = 0
        while i < size:
            if not covered[r, i]:
                i += 1
                continue
            stop = i
            high, low = x[r, i], x[r, i]
            while stop < size and covered[r, stop]:
                high, low = max(high, x[r, stop]), min(low, x[r, stop])
                stop += 1
            where[k, 0], where[k, 1], where[k, 2] = r, i, stop
            position[k] = pairwise_sum(xbar[r, i:stop]) / (stop - i)
            extent[k] = 0.5 * (high - low)
            k += 1
            i = stop
    return where, position, extent


@njit(cache=True)
def trap_cover(x, n, w, band):  # pragma: no cover - compiled
    """(xbar, covered) of X (rows, G): the centred (n + 1)-point running mean and trap cover.

    xbar is NaN where its window holds a NaN or overhangs an end. A window of w (odd) samples is
    quiet where every xbar in it is known and max - min <= band; a sample is covered where a
    quiet window's centre lies within w // 2 of it (scipy.ndimage's maximum and minimum filters
    with an infinite constant beyond the ends, then a maximum filter of the quiet mask).
    """
    rows, size = x.shape
    half, reach = n // 2, w // 2
    xbar = np.full((rows, size), np.nan)
    covered = np.zeros((rows, size), dtype=np.bool_)
    csum = np.zeros(size + 1)
    cnan = np.zeros(size + 1, dtype=np.int64)
    quiet_count = np.zeros(size + 1, dtype=np.int64)
    top = np.empty(size)
    bottom = np.empty(size)
    for r in range(rows):
        total, missing = 0.0, 0
        for i in range(size):
            value = x[r, i]
            if np.isfinite(value):
                total += value
            else:  # np.cumsum of the record with NaN as 0.0 (which also turns -0.0 into 0.0)
                total += 0.0
                missing += 1
            csum[i + 1] = total
            cnan[i + 1] = missing
        for j in range(size - n):
            if cnan[j + n + 1] - cnan[j] == 0:
                xbar[r, half + j] = (csum[j + n + 1] - csum[j]) / (n + 1)
        _window_extremes(xbar[r], reach, top, bottom)
        quiet_count[0] = 0
        for i in range(size):
            quiet = top[i] - bottom[i] <= band
            quiet_count[i + 1] = quiet_count[i] + (1 if quiet else 0)
        for i in range(size):
            lo, hi = max(i - reach, 0), min(i + reach + 1, size)
            covered[r, i] = quiet_count[hi] - quiet_count[lo] > 0
    return xbar, covered


@njit(cache=True)
def _window_extremes(values, reach, top, bottom):  # pragma: no cover - compiled
    """Max and min of `values` over [i - reach, i + reach]: +inf and -inf where any is unknown.

    A window overhanging an end holds scipy.ndimage's constant (+inf for the max, -inf for the
    min), and an unknown (NaN) value counts as that constant too.
    """
    size = values.size
    # prefix count of unknown values, so a window's unknowns are one difference
    unknown = np.zeros(size + 1, dtype=np.int64)
    for i in range(size):
        unknown[i + 1] = unknown[i] + (0 if np.isfinite(values[i]) else 1)
    # van Herk / Gil-Werman: blocks of the window's length, running extremes from both sides
    width = 2 * reach + 1
    ahead_max, ahead_min = np.empty(size), np.empty(size)
    back_max, back_min = np.empty(size), np.empty(size)
    for i in range(size):
        if i % width == 0:
            ahead_max[i], ahead_min[i] = values[i], values[i]
        else:
            ahead_max[i] = max(ahead_max[i - 1], values[i])
            ahead_min[i] = min(ahead_min[i - 1], values[i])
    for i in range(size - 1, -1, -1):
        if i == size - 1 or (i + 1) % width == 0:
            back_max[i], back_min[i] = values[i], values[i]
        else:
            back_max[i] = max(back_max[i + 1], values[i])
            back_min[i] = min(back_min[i + 1], values[i])
    for i in range(size):
        lo, hi = i - reach, i + reach
        if lo < 0 or hi >= size or unknown[hi + 1] - unknown[lo] > 0:
            top[i], bottom[i] = np.inf, -np.inf
        else:
            top[i] = max(back_max[lo], ahead_max[hi])
            bottom[i] = min(back_min[lo], ahead_min[hi])


@njit(cache=True)
def backward_swings(x, threshold):  # pragma: no cover - compiled
    """(peaks, bases, lost) of the backward swings of X (G,), NaN samples splitting it in runs.

    Within each finite run: the peaks of scipy.signal.find_peaks on the run with a floor below
    its minimum put before it (so a run that starts by moving back has a peak), each peak's
    right base from its prominence (the lowest point before X regains the peak's height), kept
    where the ground lost is at least `threshold` and the peak lies beyond every earlier kept
    swing's base. Indices are into x.
    """
    size = x.size
    peaks = np.empty(size, dtype=np.int64)
    bases = np.empty(size, dtype=np.int64)
    lost = np.empty(size)
    found = 0
    start = 0
    while start < size:
        if not np.isfinite(x[start]):
            start += 1
            continue
        stop = start
        while stop < size and np.isfinite(x[stop]):
            stop += 1
        reach = -1
        # find_peaks' local maxima of [floor, x[start:stop]]: the floor is never a peak, nor the
        # run's last sample; a plateau's peak is its middle (rounded down)
        i = start
        while i < stop - 1:
            if i == start or x[i - 1] < x[i]:
                ahead = i + 1
                while ahead < stop - 1 and x[ahead] == x[i]:
                    ahead += 1
                if x[ahead] < x[i]:
                    peak = (i + ahead - 1) // 2
                    # the right base: the first lowest point before X rises above the peak
                    base, lowest, k = peak, x[peak], peak
                    while k < stop and x[k] <= x[peak]:
                        if x[k] < lowest:
                            lowest, base = x[k], k
                        k += 1
                    drop = x[peak] - x[base]
                    if drop >= threshold:
                        if peak > reach:
                            peaks[found], bases[found], lost[found] = peak, base, drop
                            found += 1
                        reach = max(reach, base)
                    i = ahead
            i += 1
        start = stop
    return peaks[:found], bases[:found], lost[:found]

"""The compiled likelihood and Nelder-Mead search of the travel-distance fit (`ensemble`).

The fit of alpha and its profile interval evaluate the likelihood some 10^4 times per sweep
point; in Python most of each evaluation is interpreter overhead. This module is the same
arithmetic, operation for operation, compiled: the likelihood sums with NumPy's pairwise
order, calls the same scipy.special functions, and the search is scipy's Nelder-Mead (standard
coefficients, scipy's initial simplex and stopping test) with one stopping rule more, for a
simplex collapsed at a point that the values never settle at (`nelder_mead`). The order of
vertices whose values tie (outside the parameter bounds, both infinite) is fixed here by a
stable sort, where NumPy's order depends on the machine's sorting code.
tests/metrics/test_fit_kernel.py checks it against scipy.optimize.minimize on the Python
likelihood.

Numba compiles this module on first use and caches the machine code next to it.
"""

from __future__ import annotations

import ctypes
import math
from typing import Any

import numpy as np
from numba import njit
from numba.extending import get_cython_function_address


def _scipy_special(name: str, n_args: int) -> Any:
    """scipy.special's C function `name` of doubles, as a ctypes function.

    The compiled functions take it as an argument: a pointer compiled in as a global would keep
    Numba from caching them.
    """
    prototype = ctypes.CFUNCTYPE(ctypes.c_double, *[ctypes.c_double] * n_args)
    return prototype(get_cython_function_address("scipy.special.cython_special", name))


#: The special functions `nelder_mead` and `negative_log_likelihood` are given.
SPECIAL = (_scipy_special("gammaln", 1), _scipy_special("gammaincc", 2))

#: NumPy's block length for pairwise summation (PW_BLOCKSIZE in its loops).
_PAIRWISE_BLOCK = 128
#: A simplex this much smaller than xatol in every coordinate has stopped (see `nelder_mead`).
COLLAPSED = 1e-3
#: Bounds of log(sigma) in which the likelihood is finite (the normalized sample spans [0, 1]).
LOG_SIGMA_BOUNDS = (-8.0, 3.0)


@njit(cache=True)
def _block_sum(a, start, n):  # pragma: no cover - compiled
    """sum(a[start:start + n]) for n <= 128 in NumPy's order: sequential below 8, else 8 lanes."""
    if n < 8:
        total = 0.0
        for i in range(start, start + n):
            total += a[i]
        return total
    r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
    r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
    i = 8
    while i < n - (n % 8):
        j = start + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += a[start + i]
        i += 1
    return total


@njit(cache=True)
def _left_size(n):  # pragma: no cover - compiled
    """How NumPy splits a block longer than 128: half, rounded down to a multiple of 8."""
    half = n // 2
    return half - half % 8


@njit(cache=True)
def pairwise_sum(a):  # pragma: no cover - compiled
    """sum(a) in NumPy's pairwise order, so with np.sum's rounding.

    NumPy splits a block longer than 128 in two and adds the halves' sums; this walks that tree
    with an explicit stack (a cached function calling a recursive one crashes Numba's cache).
    """
    starts = np.empty(64, np.int64)
    sizes = np.empty(64, np.int64)
    left_sums = np.empty(64)
    left_done = np.zeros(64, np.bool_)
    top = 0
    starts[0], sizes[0] = 0, a.size
    while True:
        while sizes[top] > _PAIRWISE_BLOCK:  # descend to the leftmost block
            left_done[top] = False
            starts[top + 1], sizes[top + 1] = starts[top], _left_size(sizes[top])
            top += 1
        value = _block_sum(a, starts[top], sizes[top])
        while True:  # hand the sum up until a right half is still to do
            if top == 0:
                return value
            top -= 1
            if left_done[top]:
                value = left_sums[top] + value
            else:
                left_sums[top], left_done[top] = value, True
                left = _left_size(sizes[top])
                starts[top + 1], sizes[top + 1] = starts[top] + left, sizes[top] - left
                top += 1
                break


@njit(cache=True)
def log_mass(lower, d0, scale, alpha, gammaincc):  # pragma: no cover - compiled
    """Log of the generalized normal's probability above `lower` (`ensemble._log_mass`)."""
    z = (lower - d0) / scale
    tail = 0.5 * gammaincc(1.0 / alpha, abs(z) ** alpha)
    mass = tail if z >= 0 else 1.0 - tail
    return math.log(mass) if mass > 0 else -math.inf


@njit(cache=True)
def negative_log_likelihood(y, theta, log_sigma, log_alpha, scratch, special):  # pragma: no cover
    """-log L of the normalized sample y (`ensemble._negative_log_likelihood`).

    scratch: an array of y's size; special: `SPECIAL`.
    """
    gammaln, gammaincc = special
    if not LOG_SIGMA_BOUNDS[0] <= log_sigma <= LOG_SIGMA_BOUNDS[1]:
        return math.inf
    u = 0.5 * (1.0 + math.sin(theta))
    sigma, alpha = math.exp(log_sigma), math.exp(log_alpha)
    mass = log_mass(0.0, u, sigma, alpha, gammaincc)
    if not math.isfinite(mass):
        return math.inf
    constant = math.log(alpha / (2.0 * sigma)) - gammaln(1.0 / alpha)
    for i in range(y.size):
        scratch[i] = constant - abs((y[i] - u) / sigma) ** alpha
    value = -(pairwise_sum(scratch[: y.size]) - y.size * mass)
    return value if math.isfinite(value) else math.inf


@njit(cache=True)
def _objective(y, p, log_alpha, alpha_range, scratch, special):  # pragma: no cover - compiled
    """The likelihood at p = (theta, log sigma[, log alpha]): alpha free (clipped) or fixed."""
    if p.size == 3:
        log_alpha = p[2]
        if alpha_range[0] > log_alpha:
            log_alpha = alpha_range[0]
        if alpha_range[1] < log_alpha:
            log_alpha = alpha_range[1]
    return negative_log_likelihood(y, p[0], p[1], log_alpha, scratch, special)


@njit(cache=True)
def _sort_vertices(sim, fsim):  # pragma: no cover - compiled
    """Order the simplex by value, ties kept in place (insertion sort, as for short arrays)."""
    for i in range(1, fsim.size):
        value, vertex = fsim[i], sim[i].copy()
        j = i
        while j > 0 and (value < fsim[j - 1] or (fsim[j - 1] != fsim[j - 1] and value == value)):
            fsim[j] = fsim[j - 1]
            sim[j] = sim[j - 1]
            j -= 1
        fsim[j] = value
        sim[j] = vertex


@njit(cache=True)
def nelder_mead(  # pragma: no cover - compiled
    y, start, log_alpha, alpha_range, xatol, fatol, maxiter, special
):
    """The Nelder-Mead search of scipy on `_objective` from `start`: (best vertex, value, steps).

    A 3-vector start fits alpha with the rest (log alpha clipped to `alpha_range`); a
    2-vector start keeps alpha = exp(log_alpha). special: `SPECIAL`.

    One stopping rule more than scipy's: the search ends when every vertex lies within
    `COLLAPSED * xatol` of the best in every coordinate. There scipy goes on until the values
    agree to `fatol`, which at a cusp of an alpha < 1 likelihood (a data point, with sigma near
    its bound) they never do: it shrinks the simplex in place until `maxiter`, most of a
    sweep's fitting time, and returns the point it had. Elsewhere the two searches agree to
    about `fatol` in value (tests/metrics/test_fit_kernel.py).
    """
    n = start.size
    scratch = np.empty(y.size)
    sim = np.empty((n + 1, n))
    sim[0] = start
    for k in range(n):
        vertex = start.copy()
        vertex[k] = 1.05 * vertex[k] if vertex[k] != 0 else 0.00025
        sim[k + 1] = vertex
    fsim = np.empty(n + 1)
    for k in range(n + 1):
        fsim[k] = _objective(y, sim[k], log_alpha, alpha_range, scratch, special)
    _sort_vertices(sim, fsim)
    iterations = 1
    while iterations < maxiter:
        converged = collapsed = True
        for j in range(1, n + 1):
            for i in range(n):
                if not abs(sim[j, i] - sim[0, i]) <= xatol:
                    converged = False
                if not abs(sim[j, i] - sim[0, i]) <= COLLAPSED * xatol:
                    collapsed = False
            if not abs(fsim[0] - fsim[j]) <= fatol:
                converged = False
        if converged or collapsed:
            break
        xbar = sim[0].copy()
        for j in range(1, n):
            xbar += sim[j]
        xbar /= n
        worst = sim[n].copy()
        xr = 2.0 * xbar - worst
        fxr = _objective(y, xr, log_alpha, alpha_range, scratch, special)
        shrink = False
        if fxr < fsim[0]:
            xe = 3.0 * xbar - 2.0 * worst
            fxe = _objective(y, xe, log_alpha, alpha_range, scratch, special)
            if fxe < fxr:
                sim[n], fsim[n] = xe, fxe
            else:
                sim[n], fsim[n] = xr, fxr
        elif fxr < fsim[n - 1]:
            sim[n], fsim[n] = xr, fxr
        elif fxr < fsim[n]:  # contraction outside
            xc = 1.5 * xbar - 0.5 * worst
            fxc = _objective(y, xc, log_alpha, alpha_range, scratch, special)
            if fxc <= fxr:
                sim[n], fsim[n] = xc, fxc
            else:
                shrink = True
        else:  # contraction inside
            xcc = 0.5 * xbar + 0.5 * worst
            fxcc = _objective(y, xcc, log_alpha, alpha_range, scratch, special)
            if fxcc < fsim[n]:
                sim[n], fsim[n] = xcc, fxcc
            else:
                shrink = True
        if shrink:
            for j in range(1, n + 1):
                sim[j] = sim[0] + 0.5 * (sim[j] - sim[0])
                fsim[j] = _objective(y, sim[j], log_alpha, alpha_range, scratch, special)
        iterations += 1
        _sort_vertices(sim, fsim)
    best = fsim[0]
    for j in range(1, n + 1):
        if fsim[j] != fsim[j] or fsim[j] < best:
            best = fsim[j]
    return sim[0].copy(), best, iterations

"""The compiled travel-distance fit is scipy's fit, operation for operation.

The reference is the likelihood written with NumPy and scipy.special, searched by
scipy.optimize.minimize(method="Nelder-Mead"): the kernel must give the same bits wherever
NumPy's power is the C library's (everywhere but SIMD builds such as AVX-512, where it must
agree to round-off).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, special

from undulate.metrics import _fit_kernel
from undulate.metrics.ensemble import ALPHA_BOUNDS

LOG_ALPHA_RANGE = np.array([math.log(bound) for bound in ALPHA_BOUNDS])


def _numpy_power_is_libm() -> bool:
    """Whether NumPy's float64 power is the C library's here (not a SIMD library's, as on AVX-512).

    The kernel calls the C library's pow; where NumPy does too, the two agree to the bit.
    """
    rng = np.random.default_rng(0)
    z = rng.uniform(0.0, 50.0, 4096)
    return all(
        np.array_equal(np.power(z, a), [math.pow(v, a) for v in z]) for a in (0.37, 1.9, 7.3)
    )


#: Bit for bit where NumPy's power is the C library's; else round-off apart (a few ulp per term).
EXACT = _numpy_power_is_libm()


def reference_nll(y, theta, log_sigma, log_alpha):
    """-log L of the truncated generalized normal, in NumPy (the kernel's specification)."""
    if not -8.0 <= log_sigma <= 3.0:
        return math.inf
    u = 0.5 * (1.0 + math.sin(theta))
    sigma, alpha = math.exp(log_sigma), math.exp(log_alpha)
    z0 = (0.0 - u) / sigma
    tail = 0.5 * special.gammaincc(1.0 / alpha, abs(z0) ** alpha)
    mass = tail if z0 >= 0 else 1.0 - tail
    if not mass > 0:
        return math.inf
    log_density = (
        math.log(alpha / (2.0 * sigma))
        - special.gammaln(1.0 / alpha)
        - np.abs((y - u) / sigma) ** alpha
    )
    value = -(float(np.sum(log_density)) - y.size * math.log(mass))
    return value if math.isfinite(value) else math.inf


def samples(rng, n):
    """Bells, one-sided decays and spikes at zero with a tail (the shapes the fit meets)."""
    return {
        "bell": rng.normal(5.0, 1.0, n),
        "decay": rng.exponential(1.0, n),
        "spike": np.where(rng.random(n) < 0.5, 0.0, rng.exponential(0.5, n)),
    }


@pytest.mark.parametrize("size", [*range(0, 300, 7), 1000, 1023, 4096, 10_007])
def test_the_sum_rounds_as_numpy_does(size):
    rng = np.random.default_rng(size)
    a = rng.standard_normal(size) * 10.0 ** rng.uniform(-6, 6, size)  # rounding in every add
    assert _fit_kernel.pairwise_sum(a) == np.sum(a)


def test_the_likelihood_is_numpys_to_the_bit():
    rng = np.random.default_rng(2)
    scratch = np.empty(1000)
    for name, d in samples(rng, 1000).items():
        y = (d - d.min()) / np.ptp(d)
        for theta, log_sigma, log_alpha in rng.uniform([-2, -9, -1.7], [2, 4, 3.1], (300, 3)):
            expected = reference_nll(y, theta, log_sigma, log_alpha)
            got = _fit_kernel.negative_log_likelihood(
                y, theta, log_sigma, log_alpha, scratch, _fit_kernel.SPECIAL
            )
            if EXACT:
                assert got == expected, (name, theta, log_sigma, log_alpha)
            else:
                assert got == pytest.approx(expected, rel=1e-12), (name, theta, log_sigma)


@pytest.mark.parametrize("shape", ["bell", "decay", "spike"])
@pytest.mark.parametrize("free_alpha", [True, False])
def test_the_search_is_scipys_nelder_mead(shape, free_alpha):
    rng = np.random.default_rng(5)
    d = samples(rng, 300)[shape]
    y = (d - d.min()) / np.ptp(d)
    start = np.array([0.3, math.log(float(np.std(y))), math.log(2.0)])
    low, high = LOG_ALPHA_RANGE
    if free_alpha:
        objective = lambda p: reference_nll(y, p[0], p[1], min(max(float(p[2]), low), high))  # noqa: E731
        log_alpha = math.nan
    else:
        start, log_alpha = start[:2], math.log(0.7)
        objective = lambda p: reference_nll(y, p[0], p[1], log_alpha)  # noqa: E731
    expected = optimize.minimize(
        objective,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 4000},
    )
    vertex, value, steps = _fit_kernel.nelder_mead(
        y, start, log_alpha, LOG_ALPHA_RANGE, 1e-7, 1e-9, 4000, _fit_kernel.SPECIAL
    )
    assert steps == expected.nit
    if EXACT:
        assert value == expected.fun
        np.testing.assert_array_equal(vertex, expected.x)
    else:  # round-off can move the last steps of the search, within its tolerances
        assert value == pytest.approx(expected.fun, rel=1e-9)
        np.testing.assert_allclose(vertex, expected.x, atol=1e-5)


def test_a_search_stuck_at_a_cusp_stops_where_scipys_would_have_stayed():
    """A spike of distances and a narrow bunch, alpha < 1, sigma near its bound: scipy's search
    can shrink in place until maxiter; the kernel stops once the simplex has collapsed."""
    start, maxiter, stalled = np.array([-1.0, -7.5]), 2000, 0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        bunch = 0.07 + 0.002 * rng.standard_normal(250)
        d = np.concatenate(([0.0], bunch, rng.uniform(0.07, 1, 49)))
        y = (d - d.min()) / np.ptp(d)
        for log_alpha in (math.log(0.2), math.log(0.3)):
            expected = optimize.minimize(
                lambda p, a=log_alpha, y=y: reference_nll(y, p[0], p[1], a),
                start,
                method="Nelder-Mead",
                options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": maxiter},
            )
            vertex, value, steps = _fit_kernel.nelder_mead(
                y, start, log_alpha, LOG_ALPHA_RANGE, 1e-7, 1e-9, maxiter, _fit_kernel.SPECIAL
            )
            if expected.nit == maxiter:
                stalled += 1
                assert steps < maxiter / 2
            # stopped within COLLAPSED * xatol of scipy's point, its value within about fatol
            # (round-off apart where NumPy's power is not the C library's, as in the test above)
            np.testing.assert_allclose(vertex, expected.x, rtol=0, atol=1e-9 if EXACT else 1e-5)
            assert value == pytest.approx(expected.fun, rel=0, abs=1e-8 if EXACT else 1e-6)
    # the sample set has searches that scipy never finishes (where its arithmetic is this one's)
    assert stalled >= 2 or not EXACT

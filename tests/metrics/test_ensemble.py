"""MSD exponent and the stretched-exponential fit of the distribution of D."""

import math

import numpy as np
import pytest

from metrics.helpers import PERIOD_S, times, trajectory
from undulate.metrics import MetricUndefined, msd_curve, travel_distance_fit
from undulate.trajectory import Outcome


def ensemble(signals, outcomes=None, periods=10.0):
    t = times(periods)
    outcomes = outcomes or [Outcome.TIME_LIMIT] * len(signals)
    return [
        trajectory(t, s(t / PERIOD_S), outcome=o) for s, o in zip(signals, outcomes, strict=True)
    ]


def test_ballistic_ensemble_has_exponent_two():
    speeds = [0.6, 0.8, 1.0, 1.3]
    curve = msd_curve(ensemble([lambda p, v=v: v * p for v in speeds]))
    fit = curve.fit()
    # X = v t exactly: <X²> = <v²> t², so b = 2 and a = <v²> to round-off
    assert fit.exponent == pytest.approx(2.0, abs=1e-9)
    assert fit.prefactor_lambda2 == pytest.approx(np.mean(np.square(speeds)), rel=1e-9)
    assert (fit.start_periods, fit.end_periods) == (5.0, 10.0)  # the last factor of two
    # the jackknife over trials: b is exactly 2 whichever trial is left out
    assert fit.exponent_se == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(curve.ballistic_reference_lambda2, curve.t_periods**2)


def bounded(phase, settle=0.2):
    """Runs to X = 2 within a fraction of a period, then sways by 0.2 there forever."""
    return lambda p: (
        2 * (1 - np.exp(-p / settle)) + 0.2 * (np.sin(2 * np.pi * p + phase) - np.sin(phase))
    )


def test_bounded_oscillation_has_exponent_going_to_zero():
    phases = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    short = msd_curve(ensemble([bounded(ph) for ph in phases])).fit().exponent
    long = msd_curve(ensemble([bounded(ph) for ph in phases], periods=100)).fit().exponent
    # <X²> is bounded (within 4 +- 0.8): its log-log slope over the last factor of two in time
    # is at most log(1.5)/log(2), and the phases' sway averages out of <X²>
    assert abs(short) <= math.log(1.5) / math.log(2)
    assert abs(long) <= math.log(1.5) / math.log(2)
    assert abs(short) < 0.1 and abs(long) < 0.1


def test_terminated_trials_stay_where_they_localized_and_exited_ones_leave():
    signals = [lambda p: p, lambda p: p, lambda p: p, lambda p: p]
    outcomes = [Outcome.TIME_LIMIT, Outcome.TERMINATED, Outcome.EXITED, Outcome.FAILED]
    t_full, t_short = times(10), times(3)
    trials = [
        trajectory(t_full, t_full / PERIOD_S, outcome=outcomes[0]),
        trajectory(t_short, t_short / PERIOD_S, outcome=outcomes[1]),
        trajectory(t_short, t_short / PERIOD_S, outcome=outcomes[2]),
        trajectory(t_short, t_short / PERIOD_S, outcome=outcomes[3]),
    ]
    assert len(signals) == len(trials)
    curve = msd_curve(trials)
    assert curve.n_ensemble == 3  # the failed trial is left out
    at = {p: int(np.flatnonzero(np.isclose(curve.t_periods, p))[0]) for p in (2.0, 6.0)}
    assert curve.n_trials[at[2.0]] == 3 and curve.n_trials[at[6.0]] == 2  # the exited one left
    assert curve.msd_lambda2[at[2.0]] == pytest.approx(4.0)
    assert curve.msd_lambda2[at[6.0]] == pytest.approx((6.0**2 + 3.0**2) / 2)  # held at X = 3


def test_a_terminated_record_ending_in_nan_samples_is_held_and_keeps_the_window():
    """Most trials localize at once; one record's last samples are NaN (the engine stopped)."""
    t_full, t_short = times(10), times(0.6)
    nan_tail = np.where(t_short > t_short[-1] - 0.3, np.nan, 0.5 * t_short / PERIOD_S)
    trials = [trajectory(t_full, 0.1 * np.sin(np.pi * t_full / PERIOD_S))] + [
        trajectory(t_short, nan_tail if i == 0 else 0 * t_short, outcome=Outcome.TERMINATED)
        for i in range(5)
    ]
    curve = msd_curve(trials, duration_periods=10.0)
    assert np.all(curve.n_trials == 6)  # nobody leaves: the NaN tail is held, not dropped
    held = nan_tail[np.isfinite(nan_tail)][-1]  # the NaN-tailed record's last finite X
    late = np.flatnonzero(curve.t_periods >= 1.0)
    np.testing.assert_allclose(curve.x2_lambda2[1, late], held**2, rtol=1e-9)
    fit = curve.fit()
    assert (fit.start_periods, fit.end_periods) == (5.0, 10.0)
    assert abs(fit.exponent) < 0.1  # a localized ensemble


def test_fit_window_ends_at_the_first_exit():
    t_full, t_short = times(10), times(4)
    trials = [trajectory(t_full, t_full / PERIOD_S)] + [
        trajectory(t_short, t_short / PERIOD_S, outcome=Outcome.EXITED) for _ in range(3)
    ]
    fit = msd_curve(trials).fit()
    assert fit.end_periods == pytest.approx(4.0)
    with pytest.raises(MetricUndefined, match="factor of 2"):
        msd_curve(trials).fit(start_periods=3.0)


def test_empty_or_motionless_ensembles_are_undefined():
    with pytest.raises(MetricUndefined, match="empty"):
        msd_curve([])
    still = msd_curve(ensemble([lambda p: 0 * p, lambda p: 0 * p]))
    with pytest.raises(MetricUndefined, match="no trial moved"):
        still.fit()


def one_sided(rng, alpha, n, d0=0.3, scale=1.5):
    """Samples of p(D) ~ exp(-((D - D0)/s)^alpha), D >= D0: ((D-D0)/s)^alpha is Gamma(1/alpha)."""
    return d0 + scale * rng.gamma(1 / alpha, size=n) ** (1 / alpha)


def two_sided(rng, alpha, n, d0=5.0, scale=1.0):
    """Samples of p(D) ~ exp(-|(D - D0)/s|^alpha): a random sign on the one-sided ones."""
    return d0 + scale * rng.choice([-1.0, 1.0], size=n) * rng.gamma(1 / alpha, size=n) ** (
        1 / alpha
    )


@pytest.mark.parametrize(
    ("sampler", "alpha"), [(two_sided, 2.0), (two_sided, 1.3), (one_sided, 1.0), (one_sided, 1.5)]
)
def test_stretched_exponential_alpha_is_recovered_within_its_interval(sampler, alpha):
    rng = np.random.default_rng(11)
    fit = travel_distance_fit(sampler(rng, alpha, 2000), confidence=0.95)
    assert fit.alpha_low <= alpha <= fit.alpha_high
    assert fit.alpha_high - fit.alpha_low < 0.4 * alpha  # 2000 samples pin it down
    assert fit.alpha_low < fit.alpha < fit.alpha_high


def test_sixty_percent_interval_covers_the_true_alpha_about_sixty_percent_of_the_time():
    rng = np.random.default_rng(12)
    replicates = 40
    covered = sum(
        fit.alpha_low <= 1.5 <= fit.alpha_high
        for fit in (travel_distance_fit(two_sided(rng, 1.5, 200)) for _ in range(replicates))
    )
    # binomial(40, 0.6): mean 24, standard deviation 3.1; [14, 34] is +-3.2 standard deviations
    assert 14 <= covered <= 34


def test_the_fitted_density_is_normalized_and_shapes_order_as_in_the_transition():
    rng = np.random.default_rng(13)
    gaussian = travel_distance_fit(two_sided(rng, 2.0, 1000))
    exponential = travel_distance_fit(one_sided(rng, 1.0, 1000))
    assert gaussian.alpha > 1.6 > 1.2 > exponential.alpha  # alpha falls from 2 toward 1
    grid = np.linspace(exponential.lower_lambda, exponential.lower_lambda + 40, 200001)
    assert np.trapezoid(exponential.pdf(grid), grid) == pytest.approx(1.0, abs=1e-3)
    assert exponential.pdf(np.array([exponential.lower_lambda - 0.1]))[0] == 0.0


def test_distance_fit_needs_enough_distinct_samples():
    with pytest.raises(MetricUndefined, match="needs 10"):
        travel_distance_fit([1.0, 2.0, np.nan])
    with pytest.raises(MetricUndefined, match="same"):
        travel_distance_fit(np.full(50, 3.0))


ROOT_CASES = [
    (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),  # smooth, one root
    (lambda x: math.exp(x) - 10.0, -5.0, 5.0),  # steep at one end
    (lambda x: (x - 0.3) ** 3, 0.0, 1.0),  # flat at its root
    (lambda x: math.atan(50 * (x - 0.123)) + 0.01 * x, -2.0, 2.0),  # a step
    (lambda x: 40.0 * (x - 0.2) ** 2 - 0.354, 0.2, 0.9),  # the profile's excess, near-quadratic
    (lambda x: 1.0 if x >= 0.7 else -1.0, 0.0, 1.0),  # a jump: bisection only
    (lambda x: x - 0.25, 0.25, 1.0),  # a root at an end
]


@pytest.mark.parametrize(("index"), range(len(ROOT_CASES)))
@pytest.mark.parametrize("xtol", [1e-4, 2e-12])
def test_brent_root_is_scipys_brentq(index, xtol):
    from scipy import optimize

    from undulate.metrics.ensemble import brent_root

    f, a, b = ROOT_CASES[index]
    calls: list[list[float]] = [[], []]
    got = brent_root(lambda x: calls[0].append(x) or f(x), a, b, xtol=xtol)
    expected = optimize.brentq(lambda x: calls[1].append(x) or f(x), a, b, xtol=xtol)
    assert got == expected
    assert calls[0] == calls[1]  # the same steps


def test_brent_root_refuses_a_bracket_without_a_sign_change_and_a_nan():
    from undulate.metrics.ensemble import brent_root

    with pytest.raises(ValueError, match="different signs"):
        brent_root(lambda x: x * x + 1.0, -1.0, 1.0, xtol=1e-6)
    with pytest.raises(ValueError, match="NaN"):
        brent_root(lambda x: math.nan if x > 0 else -1.0, -1.0, 1.0, xtol=1e-6)
    with pytest.raises(RuntimeError, match="no root"):
        brent_root(lambda x: x**3 - 0.3, 0.0, 1.0, xtol=1e-15, maxiter=2)

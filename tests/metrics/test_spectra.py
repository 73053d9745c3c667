"""The head-torque spectrum and P_broad/P_0 against closed forms for the estimator."""

import math

import numpy as np
import pytest
from scipy import signal

from metrics.helpers import PERIOD_S, times, trajectory
from undulate.metrics import MetricUndefined, power_spectrum, torque_spectrum
from undulate.metrics.spectra import welch_density

F0 = 1.0 / PERIOD_S


def test_pure_sinusoid_at_the_gait_frequency_gives_one():
    # A segment of 10 whole periods puts f0 on bin 10; the periodic Hann window spreads it over
    # bins 9, 10, 11 (= 0.9, 1.0, 1.1 f0) with powers 1/16, 1/4, 1/16 of a²N²/4: all of it in
    # both bands, so P_broad = P_0 = a²/2 (Parseval) and the ratio is 1 to round-off.
    t = times(10)
    a = 1.7
    result = torque_spectrum(trajectory(t, torque_head_Nm=a * np.sin(2 * np.pi * F0 * t + 0.4)))
    assert result.segment_periods == 10 and result.n_segments == 1
    assert result.P0_Nm2 == pytest.approx(a**2 / 2, rel=1e-10)
    assert result.ratio == pytest.approx(1.0, abs=1e-10)


def test_harmonics_inside_the_broad_band_add_their_power():
    t = times(10)
    a1, a3, a7 = 1.0, 0.5, 0.8
    torque = (
        a1 * np.sin(2 * np.pi * F0 * t)
        + a3 * np.sin(2 * np.pi * 3 * F0 * t + 1.0)
        + a7 * np.sin(2 * np.pi * 7 * F0 * t)  # beyond 5 f0: not counted
        + 3.0  # a constant load is not spectral power (each segment's mean is removed)
    )
    result = torque_spectrum(trajectory(t, torque_head_Nm=torque))
    assert result.ratio == pytest.approx((a1**2 + a3**2) / a1**2, rel=1e-9)


def test_broadband_noise_raises_the_ratio_as_predicted():
    # white noise of variance s² has expected one-sided density 2 s²/fs on every bin; with each
    # segment's mean removed the DC bin keeps 1/6 and bin 1 loses 1/6 of it, so bins 0..50 of
    # width f0/10 hold 2 s² (5 f0)/fs and the narrow band (3 bins) 2 s² (0.3 f0)/fs.
    rate_Hz, sigma, a = 20.0, 1.0, 1.0
    t = times(2000, rate_Hz=rate_Hz)
    rng = np.random.default_rng(5)
    torque = a * np.sin(2 * np.pi * F0 * t) + sigma * rng.normal(size=t.size)
    result = power_spectrum(t, torque, F0)
    broad = a**2 / 2 + 2 * sigma**2 * 5 * F0 / rate_Hz
    narrow = a**2 / 2 + 2 * sigma**2 * 0.3 * F0 / rate_Hz
    # 399 half-overlapping segments; over 20 seeds the ratio's relative spread about this
    # prediction is 0.45 % (mean within 0.05 %), so 2 % is more than 4 standard deviations
    assert result.n_segments == 399
    assert result.ratio == pytest.approx(broad / narrow, rel=0.02)
    assert result.ratio > 1.3


def test_estimator_equals_scipy_welch():
    rng = np.random.default_rng(1)
    x = rng.normal(size=3000) + np.sin(np.arange(3000) * 0.1)
    freqs, psd = welch_density(x, 0.01, 1000, 500)
    ref_f, ref_psd = signal.welch(
        x, fs=100.0, window="hann", nperseg=1000, noverlap=500, detrend="constant"
    )
    np.testing.assert_allclose(freqs, ref_f, rtol=1e-12)
    np.testing.assert_allclose(psd, ref_psd, rtol=1e-10)


def test_a_short_record_uses_its_whole_periods_and_still_gives_one():
    t = times(4.6)
    result = torque_spectrum(trajectory(t, torque_head_Nm=np.sin(2 * np.pi * F0 * t)))
    # 4 whole periods: bins f0/4 apart, narrow band widened to the main lobe f0 +- f0/4
    assert result.segment_periods == 4
    assert result.ratio == pytest.approx(1.0, abs=1e-9)


def test_too_short_or_too_slowly_sampled_records_are_undefined():
    t = times(1.5)
    with pytest.raises(MetricUndefined, match="1 whole gait period"):
        torque_spectrum(trajectory(t, torque_head_Nm=np.sin(2 * np.pi * F0 * t)))
    slow = times(10, rate_Hz=4.0)  # Nyquist 2 Hz < 5 f0 = 2.5 Hz
    with pytest.raises(MetricUndefined, match="does not reach"):
        power_spectrum(slow, np.sin(2 * np.pi * F0 * slow), F0)
    with pytest.raises(MetricUndefined, match="unknown"):
        power_spectrum(slow, slow, math.nan)


def test_nan_samples_restrict_the_spectrum_to_the_longest_clean_stretch():
    t = times(30)
    torque = np.sin(2 * np.pi * F0 * t)
    torque[100] = np.nan  # early dropout: 29.7 clean periods remain
    result = power_spectrum(t, torque, F0)
    assert result.ratio == pytest.approx(1.0, abs=1e-9)
    assert result.n_segments == 4  # 10-period segments, 5 periods apart, in 29 periods


def test_missing_torque_channel_raises_missing_channel():
    from undulate.trajectory import MissingChannelError

    with pytest.raises(MissingChannelError):
        torque_spectrum(trajectory(times(10), np.zeros(2001)))

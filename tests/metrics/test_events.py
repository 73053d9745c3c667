"""Backward-motion events and trapping episodes on signals whose answer is known."""

import numpy as np
import pytest

from undulate.metrics import MetricUndefined, backward_motion_events, trapping_episodes

STEP = 1.0 / 200  # the detectors' grid step [periods]: boundaries are exact to one step


def periods(span: float, per_period: int = 250) -> np.ndarray:
    return np.linspace(0.0, span, int(span * per_period) + 1)


def test_backward_swing_is_an_event_from_peak_to_lowest_point():
    # forward at 1, back at 0.5 from t = 3 to 4, forward again (wavelengths, periods)
    t = periods(8)
    x = np.where(t < 3, t, np.where(t < 4, 3 - 0.5 * (t - 3), 2.5 + (t - 4)))
    (event,) = backward_motion_events(t, x)
    assert event.start_periods == pytest.approx(3.0, abs=STEP)
    assert event.end_periods == pytest.approx(4.0, abs=STEP)
    assert event.position_lambda == pytest.approx(3.0, abs=0.01)
    assert event.extent_lambda == pytest.approx(0.5, abs=0.01)


def test_zigzags_within_a_swing_belong_to_it_and_a_start_backward_counts():
    t = periods(6)
    # back from X = 0 at once, with a small forward bump on the way down; then forward
    down = -0.3 * t + np.where((t > 0.4) & (t < 0.6), 0.5 * (t - 0.4), 0.0)
    down = np.where(t >= 0.6, -0.3 * t + 0.1, down)
    x = np.where(t < 1, down, -0.2 + (t - 1))
    (event,) = backward_motion_events(t, x)
    assert event.start_periods == pytest.approx(0.0, abs=STEP)
    assert event.end_periods == pytest.approx(1.0, abs=STEP)
    assert event.extent_lambda == pytest.approx(0.2, abs=0.01)


def test_sway_that_loses_less_than_the_threshold_is_not_backward_motion():
    # x = v t + a sin(w t) with v = 0.5, a = 0.05, w = 4 pi: it moves back part of every half
    # period; from a maximum (cos wt = -v/(a w)) to the next minimum it loses
    # 2 a sin(phi) - v (2 pi - 2 phi)/w = 0.0087 wavelengths, below the 0.05 threshold
    t = periods(10)
    v, a, w = 0.5, 0.05, 4 * np.pi
    x = v * t + a * np.sin(w * t)
    assert backward_motion_events(t, x) == []
    phi = np.arccos(-v / (a * w))
    lost = 2 * a * np.sin(phi) - v * (2 * np.pi - 2 * phi) / w
    events = backward_motion_events(t, x, threshold_lambda=0.5 * lost)
    assert len(events) == 20  # two sways a period for 10 periods
    assert all(e.extent_lambda == pytest.approx(lost, rel=0.01) for e in events)
    assert events[1].duration_periods == pytest.approx(2 * (np.pi - phi) / w, abs=2 * STEP)


def trapped_signal(t: np.ndarray) -> np.ndarray:
    """Forward at 1 until t = 3, sways by 0.3 around X = 3 until t = 7, then forward again."""
    sway = 3 + 0.3 * np.sin(2 * np.pi * (t - 3))
    return np.where(t < 3, t, np.where(t < 7, sway, 3 + (t - 7)))


def test_trapping_episode_where_and_how_long():
    t = periods(10)
    episodes = trapping_episodes(t, trapped_signal(t))
    assert len(episodes) == 1
    (episode,) = episodes
    # the one-period running mean is exactly 3 on [3.5, 6.5] and leaves the 0.25 band within
    # half a period of the trap's ends (3 and 7)
    assert 2.5 <= episode.start_periods <= 3.5
    assert 6.5 <= episode.end_periods <= 7.5
    assert episode.position_lambda == pytest.approx(3.0, abs=0.05)
    assert 0.25 <= episode.extent_lambda <= 0.4  # sway amplitude 0.3, blurred by the edges
    # every swing of the trap loses 0.6 wavelengths, but belongs to the trap
    assert backward_motion_events(t, trapped_signal(t)) == []


def test_two_traps_give_two_episodes_at_their_places():
    t = periods(14)
    x = np.where(
        t < 2,
        t,
        np.where(t < 5, 2.0, np.where(t < 8, 2 + (t - 5), np.where(t < 11, 5.0, 5 + t - 11))),
    )
    x = x + 0.2 * np.sin(2 * np.pi * t)
    episodes = trapping_episodes(t, x)
    assert [round(e.position_lambda, 1) for e in episodes] == [2.0, 5.0]
    assert all(2.0 <= e.duration_periods <= 4.0 for e in episodes)  # traps of 3 periods


def test_ballistic_motion_has_no_episode_and_a_slow_creep_is_a_trap():
    t = periods(10)
    assert trapping_episodes(t, 0.2 * t) == []  # 0.4 over the 2-period window: moving
    # 0.1 per period: 0.2 over the window, within the 0.25 band (documented rule)
    (creep,) = trapping_episodes(t, 0.1 * t)
    assert creep.start_periods == pytest.approx(0.5, abs=2 * STEP)
    assert creep.end_periods == pytest.approx(9.5, abs=2 * STEP)


def test_gaps_never_create_events():
    t = periods(10)
    x = t.copy()
    x[1000:1200] = np.nan  # 0.8 periods missing
    assert backward_motion_events(t, x) == []
    assert trapping_episodes(t, x) == []


def test_isolated_reversals_are_counted_and_too_short_records_have_no_traps():
    t = periods(2)
    x = np.where(t < 1, t, np.where(t < 1.2, 1 - (t - 1), 0.8 + (t - 1.2)))
    (event,) = backward_motion_events(t, x)  # 2 periods: no trap search, the reversal counts
    assert event.extent_lambda == pytest.approx(0.2, abs=0.01)
    with pytest.raises(MetricUndefined, match="needs 3"):
        trapping_episodes(t, t)

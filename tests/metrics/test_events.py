"""Backward-motion events and trapping episodes on signals whose answer is known."""

import numpy as np
import pytest

from undulate.metrics import MetricUndefined, backward_motion_events, trapping_episodes

STEP = 1.0 / 200  # the detectors' grid step [periods]: boundaries are exact to one step


def periods(span: float, per_period: int = 250) -> np.ndarray:
    return np.linspace(0.0, span, int(span * per_period) + 1)


def test_backward_event_matches_the_closed_form_of_the_rule():
    # forward at 1, back at 0.5 from t = 3 to 4, forward again (wavelengths, periods)
    t = periods(8)
    x = np.where(t < 3, t, np.where(t < 4, 3 - 0.5 * (t - 3), 2.5 + (t - 4)))
    events = backward_motion_events(t, x)
    # v(t) = X(t+1/2) - X(t-1/2) is 4.75 - 1.5 t on [2.5, 3.5] and 1.5 t - 5.75 on [3.5, 4.5]:
    # below -0.05 exactly for 3.2 < t < 3.8
    assert len(events) == 1
    (event,) = events
    assert event.start_periods == pytest.approx(3.2, abs=2 * STEP)
    assert event.end_periods == pytest.approx(3.8, abs=2 * STEP)
    assert event.position_lambda == pytest.approx(2.9, abs=0.01)  # X(3.2)
    assert event.extent_lambda == pytest.approx(0.3, abs=0.01)  # X(3.2) - X(3.8)


def test_sway_within_each_cycle_is_not_backward_motion():
    t = periods(10)
    # instantaneous velocity 1 + 1.2 pi cos(4 pi t) is negative part of every cycle
    x = t + 0.3 * np.sin(4 * np.pi * t)
    assert backward_motion_events(t, x) == []


def test_a_threshold_of_zero_counts_any_net_backward_period():
    t = periods(6)
    x = np.where(t < 3, 0.02 * t, 0.06 - 0.02 * (t - 3))  # creeps back at 0.02 per period
    assert backward_motion_events(t, x) == []  # below the default 0.05 threshold
    events = backward_motion_events(t, x, threshold_lambda=0.0)
    assert len(events) == 1 and events[0].start_periods == pytest.approx(3.0, abs=2 * STEP)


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
    # inside the trap the sway cancels over each period: no backward motion there (entering it,
    # the first sway does carry the robot back for part of a period)
    inside = [e for e in backward_motion_events(t, trapped_signal(t)) if e.end_periods > 3.6]
    assert [e for e in inside if e.start_periods < 6.4] == []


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


def test_records_too_short_for_the_rule_are_undefined():
    t = periods(2)
    assert backward_motion_events(t, t) == []
    with pytest.raises(MetricUndefined, match="needs 3"):
        trapping_episodes(t, t)
    short = periods(0.5)
    with pytest.raises(MetricUndefined, match="needs 1"):
        backward_motion_events(short, short)

"""The built-in termination rules: the paper's (Methods, "Simulation Parameters and Protocol")."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from undulate.termination.base import TerminationContext, TerminationRuleSpec
from undulate.trajectory import Outcome, Trajectory

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


def _first_true(mask: Any) -> int | None:
    import numpy as np

    hits = np.flatnonzero(np.asarray(mask))
    return int(hits[0]) if hits.size else None


class ExitRule(TerminationRuleSpec):
    """Success: the chosen body point has passed the channel's end, x > channel_length."""

    kind: Literal["exit"] = "exit"
    point: Literal["tail", "com", "head"] = Field(
        "com", description="which point must pass the exit: tail module, center of mass, or head"
    )
    outcome: ClassVar[Outcome] = Outcome.EXITED

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        """First sample with the point past the exit."""
        if self.point == "com" or trajectory.body_points_m is None:
            if trajectory.com_m is None:
                return None
            x = trajectory.com_m[:, 0]
        else:
            x = trajectory.body_points_m[:, 0 if self.point == "head" else -1, 0]
        return _first_true(x > context.layout.channel_length_m)


class FlipRule(TerminationRuleSpec):
    """The robot flipped out of the plane: any body point above `height_m` (paper: 15 cm)."""

    kind: Literal["flip"] = "flip"
    height_m: float = Field(
        0.15, gt=0, description="height above the floor that ends the trial [m]"
    )

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        """First sample with a body point above the threshold."""
        if trajectory.body_points_m is None:
            return None
        return _first_true(trajectory.body_points_m[:, :, 2].max(axis=1) > self.height_m)


class TrappedRule(TerminationRuleSpec):
    """No net progress: x_cm(t) - x_cm(t - K T) below `min_progress_wavelengths` * lambda.

    The window lies after the start transient (`TerminationContext.transient_end_s`): a robot
    still ramping its amplitude in is not judged, so the rule fires at the transient's end plus
    K periods at the earliest.
    """

    kind: Literal["trapped"] = "trapped"
    window_cycles: float = Field(
        3.0, gt=0, description="window K over which progress is measured [cycles]"
    )
    min_progress_wavelengths: float = Field(
        0.25, description="least net advance over the window, in body wavelengths"
    )

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        """First sample, a window past the transient, whose advance over the window is too small."""
        import numpy as np

        if trajectory.com_m is None:
            return None
        t = trajectory.time_s
        x = trajectory.com_m[:, 0]
        window_s = self.window_cycles * context.period_s
        past = np.searchsorted(t, t - window_s + 1e-9, side="right") - 1
        after_s = context.transient_end_s(trajectory)
        valid = (t - window_s - t[0] >= after_s - 1e-9) & (past >= 0)
        progress = x - x[np.clip(past, 0, None)]
        return _first_true(
            valid & (progress < self.min_progress_wavelengths * context.wavelength_m)
        )


class OverloadRule(TerminationRuleSpec):
    """A motor overloaded: some |torque| >= `fraction_of_limit` of the cap for `duration_s`."""

    kind: Literal["overload"] = "overload"
    duration_s: float = Field(1.0, gt=0, description="time at the limit that ends the trial [s]")
    fraction_of_limit: float = Field(
        0.98, gt=0, le=1, description="fraction of the torque limit that counts as saturated"
    )

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        """First sample at which some joint has been saturated for `duration_s`."""
        import numpy as np

        if trajectory.joint_torques_Nm is None or trajectory.n_samples == 0:
            return None
        torque = np.abs(trajectory.joint_torques_Nm)
        saturated = torque >= self.fraction_of_limit * context.torque_limit_Nm
        t = trajectory.time_s[:, None]
        previous = np.vstack([np.zeros((1, saturated.shape[1]), bool), saturated[:-1]])
        rising = saturated & ~previous
        run_start = np.maximum.accumulate(np.where(rising, t, -np.inf), axis=0)
        elapsed = np.where(saturated, t - run_start, -np.inf)
        return _first_true((elapsed >= self.duration_s - 1e-12).any(axis=1))


class TimeLimitRule(TerminationRuleSpec):
    """The trial ran its time: `cycles` gait periods (default: the gait's own cycle count)."""

    kind: Literal["time_limit"] = "time_limit"
    cycles: float | None = Field(None, gt=0, description="gait cycles; default: gait.cycles")
    outcome: ClassVar[Outcome] = Outcome.TIME_LIMIT

    def limit_s(self, context: TerminationContext) -> float:
        """The time limit [s]."""
        return context.duration_s if self.cycles is None else self.cycles * context.period_s

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        """First sample at or past the limit."""
        return _first_true(trajectory.time_s >= self.limit_s(context) - 1e-9)

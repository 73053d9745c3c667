"""The trajectory record: the one currency every backend produces and everything downstream reads.

A `Trajectory` holds plain numpy arrays whose names carry their units, plus the outcome of the
trial. A channel that a backend (or a hardware log) cannot supply is `None`, and `channels` lists
the ones that are present, so a metric can refuse honestly instead of inventing data.

Conventions (shared by every backend):
- the channel axis is +x, the floor is z = 0, the channel centerline is y = 0;
- body point 0 is the head module, point N the tail module; joint m (1-based, m = 1..N) joins
  module m-1 and module m, so `joint_angles_rad[:, m-1]` is joint m of the paper's Eq. 1;
- the robot travels head-first toward +x.
"""

from __future__ import annotations

import copy
import dataclasses
from enum import StrEnum
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    FloatArray = NDArray[np.floating[Any]]

# numpy is imported where it computes, so validating a scenario (`undulate validate`), whose
# termination rules name `Outcome`, does not load it (benchmarks/bench_startup.py).


def __getattr__(name: str) -> Any:
    """`FloatArray`, the channels' array type, made when a module first imports it."""
    if name == "FloatArray":
        import numpy as np
        from numpy.typing import NDArray

        alias = globals()[name] = NDArray[np.floating[Any]]
        return alias
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class Outcome(StrEnum):
    """How a trial ended. Every trial ends with exactly one outcome and one reason string."""

    EXITED = "exited"  # passed through the channel's end: success
    TERMINATED = "terminated"  # a termination rule stopped it inside the channel: localized
    TIME_LIMIT = "time_limit"  # ran every gait cycle without exiting or being terminated
    FAILED = "failed"  # the simulation itself failed (divergence, exception, dead worker)


#: Channel names, in the order the record stores them.
CHANNELS = (
    "com_m",
    "body_points_m",
    "joint_angles_rad",
    "commanded_angles_rad",
    "joint_torques_Nm",
)
#: Each channel's dimensions: time, then the robot's (points, joints) and space.
_CHANNEL_NDIM = {
    "com_m": 2,
    "body_points_m": 3,
    "joint_angles_rad": 2,
    "commanded_angles_rad": 2,
    "joint_torques_Nm": 2,
}


@dataclasses.dataclass(repr=False)
class Trajectory:
    """What one trial produced.

    Attributes:
        time_s: (T,) sample times [s], starting at 0, strictly increasing.
        com_m: (T, 3) center of mass [m], or None.
        body_points_m: (T, P, 3) module centers, head first [m], or None.
        joint_angles_rad: (T, N) achieved joint angles [rad], or None.
        commanded_angles_rad: (T, N) commanded joint angles [rad], or None.
        joint_torques_Nm: (T, N) torque the actuators applied [N·m], or None.
        outcome: how the trial ended.
        reason: the termination rule's name or the failure message, one line.
        wavelength_m: the gait's body wavelength along the channel, the unit of distance the
            paper reports in [m].
        period_s: the gait period, the paper's unit of time [s].
        attrs: small JSON-able facts about the trial (backend, config and trial index, seed,
            initial phase, ...).
    """

    time_s: FloatArray
    outcome: Outcome
    reason: str
    wavelength_m: float
    period_s: float
    com_m: FloatArray | None = None
    body_points_m: FloatArray | None = None
    joint_angles_rad: FloatArray | None = None
    commanded_angles_rad: FloatArray | None = None
    joint_torques_Nm: FloatArray | None = None
    attrs: dict[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        import numpy as np

        self.outcome = Outcome(self.outcome)
        time_s = self.time_s = np.asarray(self.time_s, dtype=float)
        n_samples = time_s.shape[0]
        if time_s.ndim != 1:
            raise ValueError(f"time_s must be 1-D, got shape {time_s.shape}")
        if n_samples > 1 and not (time_s[1:] > time_s[:-1]).all():
            raise ValueError("time_s must be strictly increasing")
        for name, ndim in _CHANNEL_NDIM.items():
            value = getattr(self, name)
            if value is None:
                continue
            value = np.asarray(value)
            if value.ndim != ndim or value.shape[0] != n_samples:
                raise ValueError(
                    f"{name} must have {ndim} dimensions and {n_samples} samples, "
                    f"got shape {value.shape}"
                )
            setattr(self, name, value)

    def __repr__(self) -> str:
        """One line: outcome, samples, duration, channels (the arrays are not printed)."""
        duration_s = float(self.time_s[-1]) if self.n_samples else 0.0
        where = ", ".join(
            f"{key}={self.attrs[key]}"
            for key in ("backend", "config_index", "trial_index")
            if key in self.attrs
        )
        return (
            f"Trajectory({self.outcome.value!r}, {self.n_samples} samples over {duration_s:.3g} s"
            f", channels: {', '.join(self.channels) or 'none'}"
            + (f"; {where}" if where else "")
            + ")"
        )

    def _repr_html_(self) -> str:
        """A small table for notebooks: what the record holds, each channel's shape."""
        import html

        rows = "".join(
            f"<tr><td>{name}</td><td>{' × '.join(map(str, getattr(self, name).shape))}</td></tr>"
            for name in self.channels
        )
        return (
            f"<p>{html.escape(repr(self))}</p><p>reason: {html.escape(self.reason)}</p>"
            f"<table><tr><th>channel</th><th>shape</th></tr>{rows}</table>"
        )

    @property
    def channels(self) -> tuple[str, ...]:
        """Names of the channels this record holds."""
        return tuple(name for name in CHANNELS if getattr(self, name) is not None)

    @property
    def n_samples(self) -> int:
        """Number of samples T."""
        return int(self.time_s.shape[0])

    def require(self, *names: str) -> None:
        """Raise `MissingChannelError` unless every named channel is present."""
        missing = [name for name in names if getattr(self, name) is None]
        if missing:
            raise MissingChannelError(missing, self.attrs.get("source", "this trajectory"))

    def truncated(self, n_samples: int) -> Trajectory:
        """The first `n_samples` samples, with the same outcome and attributes."""
        return self.sliced(slice(0, n_samples))

    def sliced(self, rows: slice) -> Trajectory:
        """The samples in `rows`, with the same outcome and attributes (the same attrs dict).

        A slice of a checked record is checked already, so the copy skips `__post_init__`:
        the metrics slice every record at the end of its start transient.
        """
        record = copy.copy(self)
        record.time_s = self.time_s[rows]
        for name in CHANNELS:
            value = getattr(self, name)
            if value is not None:
                setattr(record, name, value[rows])
        return record


class MissingChannelError(LookupError):
    """A metric or viewer needs a channel that this trajectory does not have."""

    def __init__(self, missing: list[str], source: str) -> None:
        self.missing = missing
        super().__init__(
            f"{source} has no {', '.join(missing)} channel: this quantity is undefined"
        )

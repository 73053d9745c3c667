"""The paper's measurements, computed the same way for every backend and for hardware logs.

Every travel and spectral metric is measured from the end of the start transient
(`start_transient_s`, `after_transient`). Per trial (`trial_metrics`): X(t) in wavelengths
against time in periods, the travel distance D and D per completed period, backward-motion and
trapping episodes, the head-torque spectrum and P_broad/P_0, joint tracking and the gait
frequency. Per configuration (`configuration_metrics`): <D> per period, the termination
probability, the MSD exponent, the stretched-exponential alpha of the distribution of D with its
interval, P_broad/P_0 across trials. `build_tables` makes both tables of a run (the store
writes them: `undulate.store.tables`); `trial_rows` is its per-trial half, which a worker
computes beside the shard it ran, and `tables_from_trial_rows` the rest. Definitions and
choices: docs/metrics.md.
"""

from undulate.metrics.base import (
    MetricUndefined,
    after_transient,
    configured_start_transient_s,
    start_transient_s,
)
from undulate.metrics.ensemble import (
    MSDCurve,
    MSDFit,
    PositionTrace,
    StretchedExponentialFit,
    msd_curve,
    position_trace,
    travel_distance_fit,
)
from undulate.metrics.plugins import TrialMetric
from undulate.metrics.spectra import TorqueSpectrum, power_spectrum, torque_spectrum
from undulate.metrics.tables import (
    CONFIG_COLUMNS,
    SUMMARY_COLUMNS,
    TABLES_VERSION,
    TRIAL_COLUMNS,
    TrialRows,
    build_tables,
    configuration_metrics,
    metric_plugins,
    protocol_duration_s,
    summary_table,
    tables_from_trial_rows,
    trial_metrics,
    trial_rows,
)
from undulate.metrics.timebase import gait_frequency_Hz, gait_period
from undulate.metrics.tracking import JointTracking, joint_tracking, trajectory_tracking
from undulate.metrics.travel import (
    Episode,
    TravelDistance,
    backward_motion_events,
    center_of_mass_x_m,
    position_in_wavelengths,
    trapping_episodes,
    travel_distance,
)

__all__ = [
    "CONFIG_COLUMNS",
    "SUMMARY_COLUMNS",
    "TABLES_VERSION",
    "TRIAL_COLUMNS",
    "Episode",
    "JointTracking",
    "MSDCurve",
    "MSDFit",
    "MetricUndefined",
    "PositionTrace",
    "StretchedExponentialFit",
    "TorqueSpectrum",
    "TravelDistance",
    "TrialMetric",
    "TrialRows",
    "after_transient",
    "backward_motion_events",
    "build_tables",
    "center_of_mass_x_m",
    "configuration_metrics",
    "configured_start_transient_s",
    "gait_frequency_Hz",
    "gait_period",
    "joint_tracking",
    "metric_plugins",
    "msd_curve",
    "position_in_wavelengths",
    "position_trace",
    "power_spectrum",
    "protocol_duration_s",
    "start_transient_s",
    "summary_table",
    "tables_from_trial_rows",
    "torque_spectrum",
    "trajectory_tracking",
    "trapping_episodes",
    "travel_distance",
    "travel_distance_fit",
    "trial_metrics",
    "trial_rows",
]

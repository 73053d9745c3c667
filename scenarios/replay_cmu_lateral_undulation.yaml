# Replays a real CMU snake-robot log pair (lateral undulation), recorded on a 16-module robot
# whose joints alternate between the lateral and the dorsal plane (even-numbered joints bend in the
# ground plane). The logs live outside the project, in ../shared/data/hardware_logs/cmu_snakelib/
# (see its README.md); paths are relative to this file. Where they are absent, `undulate validate`
# says so and the tests skip.
#
# The logs carry joint angles only: joint tracking, frequency and spectra are measured; travel
# distance, MSD and trapping are undefined (no body positions) and the record says so.
#   undulate run scenarios/replay_cmu_lateral_undulation.yaml --backend replay
name: replay_cmu_lateral_undulation
description: "CMU snake robot, lateral undulation: the lateral (even-numbered) joints carry a travelling wave, the dorsal ones stay near zero (real hardware log, replayed)."
robot:
  n_joints: 16
  # Not in the logs: the published SEA Snake module length and diameter. They only scale the body
  # shape drawn from the joint angles; no joint metric depends on them.
  link_pitch_m: 0.064
  module_length_m: 0.064
  module_width_m: 0.051
  module_height_m: 0.051
  module_mass_kg: 0.205
terrain:
  # The logs were not recorded in a boulder channel: a plain floor, for the viewer only.
  kind: drag_landscape
  delta: 0.0
# Without body positions no rule can decide how a trial ended: the whole log is replayed.
termination: []
trials:
  count: 1
  randomize_phase: false
recording:
  rate_Hz: 100.0  # the logs' own rate: rows about 10 ms apart
backends:
  replay:
    reader: joint_csv
    files:
      - commands: ../../shared/data/hardware_logs/cmu_snakelib/joint_commands_lateral_undulation.csv
        states: ../../shared/data/hardware_logs/cmu_snakelib/joint_states_lateral_undulation.csv
    angle_unit: rad
    planar_joints: [2, 4, 6, 8, 10, 12, 14, 16]
    # The gait's frequency is not known a priori: the metrics estimate it from the angles.
    period_s: unknown
    wavelength_m: unknown

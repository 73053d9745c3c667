# Generalized resistive force theory (the paper's Theory section and Methods, "Model
# Derivation"), run by the rft backend: a prescribed undulation in the drag-anisotropy landscape
# xi(x) = 1 + Delta sin(2 pi x/a) + Gamma sin(2 pi beta x/a), sweeping Gamma/Delta.
# docs/physics/rft.md derives the model and lists the results:
#   undulate run scenarios/rft_golden.yaml --backend rft
name: rft_golden
description: "Golden-mean drag landscape: ballistic, then backward events and transient traps, then permanent trapping (paper Fig. 4C, 5A, 6A-C)."
terrain:
  kind: drag_landscape
  # Lock parameter epsilon = pi^2 (b/lambda)^2 Delta = 1.10 with the gait's amplitude
  # (b/lambda = 0.184): phase-locked, ballistic motion at Gamma = 0 needs epsilon >= 1.
  delta: 3.3
  gamma_over_delta: 0.0
  beta: golden
  # The landscape is unbounded; the channel length only sizes the viewers' drawing.
  channel_length_m: 8.0
gait:
  kind: serpenoid
  amplitude_deg: 50
  frequency_Hz: 0.5
  cycles: 10
# Only the time limit: an oscillatory trap is a localization, but cutting the record there
# would lose the periodic torque of the trapped state (paper Fig. 6A, bottom). The metrics find
# traps and backward events in the full record; each trajectory's attrs also say whether the
# trapped rule below (backends.rft.localization) holds at the end (rft_localized).
termination:
  - kind: time_limit
trials:
  count: 200
  seed: 1
  # Start anywhere over ten wavelengths (twenty base periods), so the trials sample the
  # landscape's quasi-periodic pattern, not one spot of it.
  position_jitter_m: 3.1
recording:
  # 40 samples per period: the torque spectrum's 0-5 f band needs more than 10.
  rate_Hz: 20
  # What the metrics use: the center of mass (travel, traps, MSD) and the joint torques (the
  # head-torque spectrum). The body follows the prescribed wave, so its points and joint
  # angles are functions of the center's path: `undulate view` and the report rebuild them
  # from it (RFTBackend.derived_channels) instead of storing three times the data. To store
  # them anyway: recording.channels=[com_m,body_points_m,joint_torques_Nm].
  channels: [com_m, joint_torques_Nm]
sweep:
  axes:
    - parameter: terrain.gamma_over_delta
      values: [0.0, 0.25, 0.5, 0.625, 0.75, 0.875, 1.0, 1.25, 1.5, 2.0]
backends:
  rft:
    # At least 64 DOP853 steps per period keep positions within 1e-6 lambda of a fine-step
    # reference (benchmarks/bench_rft.py); the backend rounds up to 80 here, so that each of
    # the 40 samples per period is a step end.
    steps_per_period: 64
    localization:
      kind: trapped
      window_cycles: 3
      min_progress_wavelengths: 0.25

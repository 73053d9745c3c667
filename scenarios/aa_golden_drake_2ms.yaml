# The paper's main experiment (Fig. 2) on the Drake backend at its converged step: 2 ms instead
# of the default 10 ms, which makes the robot flip too early at h/d >= 0.3
# (docs/physics/drake.md, section 7.4). About five times slower than the default.
name: aa_golden_drake_2ms
description: Golden-mean AA boulder channel, h/d swept from 0 to 1, Drake at a 2 ms step.
terrain:
  kind: aubry_andre
  beta: golden
  perturbing_top_height_d: 0.0
gait:
  kind: serpenoid
  amplitude_deg: 50
  frequency_Hz: 0.5
  cycles: 10
trials:
  count: 4
  seed: 1
sweep:
  axes:
    - parameter: terrain.perturbing_top_height_d
      values: [0.0, 0.3, 0.5, 0.65, 0.8, 1.0]
backends:
  drake:
    time_step_s: 0.002

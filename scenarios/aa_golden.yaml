# The paper's main experiment (Fig. 2): golden-mean Aubry-André boulders, sweeping the
# perturbing-row height h/d. Defaults give a few-minute run; `--trials 1000` is the paper's scale.
name: aa_golden
description: Golden-mean AA boulder channel, perturbing height h/d swept from 0 to 1 (paper Fig. 2).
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

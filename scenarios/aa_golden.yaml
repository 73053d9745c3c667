# The paper's main experiment (Fig. 2): golden-mean Aubry-André boulders, sweeping the
# perturbing-row height h/d. 16 trials at each of four heights: h = 0 (ballistic, about one
# wavelength per period), 0.5 (travel falls, two trials in three terminate), 0.65 and 1.0
# (localized, every trial terminates). These are points of the strict convergence test
# (docs/physics/drake.md, section 12); h/d = 0.3 is left out because its trials run their full
# 20 s over the caps and alone cost as much as the other four points together on Drake
# (docs/physics/drake.md, section 14). `--trials 1000` is the paper's scale, and
# `sweep.axes.0.values=[0,0.3,0.5,0.65,0.8,1]` the finer sweep.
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
  count: 16
  seed: 1
sweep:
  axes:
    - parameter: terrain.perturbing_top_height_d
      values: [0.0, 0.5, 0.65, 1.0]

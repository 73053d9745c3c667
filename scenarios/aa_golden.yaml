# The paper's main experiment (Fig. 2): golden-mean Aubry-André boulders, sweeping the
# perturbing-row height h/d. 16 trials at each of three heights: h = 0 (ballistic, about one
# wavelength per period), 0.5 (travel falls to a third, two trials in three terminate) and
# 0.65 (localized, every trial terminates within a few periods), all points of the strict
# convergence test (docs/physics/drake.md, section 12). h/d = 0.3 and 1.0 are left out of the
# default because on Drake each costs more than these three together (0.3 runs every trial its
# full 20 s over the caps; at h = d a step costs about four times one at h = 0;
# docs/physics/drake.md, section 14). `--trials 1000` is the paper's scale, and
# `sweep.axes.0.values=[0,0.3,0.5,0.65,0.8,1]` the full sweep.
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
      values: [0.0, 0.5, 0.65]

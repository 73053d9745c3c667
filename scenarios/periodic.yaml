# The strictly periodic channel (h = 0): the robot should pass at about one wavelength per cycle.
name: periodic
description: Base boulder row only (h = 0), the ballistic reference of the paper's Fig. 1C.
terrain:
  kind: aubry_andre
  perturbing_top_height_d: 0.0
trials:
  count: 4
  seed: 1

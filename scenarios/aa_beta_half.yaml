# Rational commensurability beta = 1/2 (paper Fig. 5B), perturbing height h/d swept.
name: aa_beta_half
description: AA boulder channel with beta = 1/2, perturbing height h/d swept (paper Fig. 5B).
terrain:
  kind: aubry_andre
  beta: "1/2"
trials:
  count: 4
  seed: 1
sweep:
  axes:
    - parameter: terrain.perturbing_top_height_d
      values: [0.0, 0.3, 0.5, 0.65, 0.8, 1.0]

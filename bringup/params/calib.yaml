# Wing model identification (`flexstereo calib`), see docs/filter.md.
variance_inflation: 1.1   # factor on the identified variances (paper: +10 %, an imperfect calibration)
min_sigma_rot_rad: 1.0e-6 # floor per axis: a rigid recording still yields a valid prior
min_sigma_pos_m: 1.0e-6
skip_initial_s: 0.0       # drop the settling transient at the start of a recording
min_samples: 10
correlated: true          # also identify the axes' correlations (roll and z move together); false = the paper's diagonal model
correlation_shrinkage: 0.01 # off-diagonal correlations scaled by 0.99 so a near-exact relation stays positive definite
quadratic:                # second-order terms: these axes as quadratic functions of the regressors (docs/filter.md)
  axes: [pitch, yaw, x, y, z]  # the span shortens with the square of the bend (y), the tip's lift curves away from the roll line (z), the twist (yaw, x) sits still in small bends and grows in large ones; [] = the Gaussian alone
  regressors: [roll]      # the bend itself, the axis the IMUs and vision resolve best
  min_residual_fraction: 0.03  # residual sigma floor, fraction of the axis's sigma: how the terms extrapolate into a gust (tuning flights, gusts x2)
  max_information_share: 1.0   # keep a term only if its residual variance is at most this share of the Gaussian's given the regressors (1: the curve at least as tight as the line)

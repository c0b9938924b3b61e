# Wing model identification (`flexstereo calib`), see docs/filter.md.
variance_inflation: 1.1   # factor on the identified variances (paper: +10 %, an imperfect calibration)
min_sigma_rot_rad: 1.0e-6 # floor per axis: a rigid recording still yields a valid prior
min_sigma_pos_m: 1.0e-6
skip_initial_s: 0.0       # drop the settling transient at the start of a recording
min_samples: 10
correlated: true          # also identify the axes' correlations (roll and z move together); false = the paper's diagonal model
correlation_shrinkage: 0.01 # off-diagonal correlations scaled by 0.99 so a near-exact relation stays positive definite

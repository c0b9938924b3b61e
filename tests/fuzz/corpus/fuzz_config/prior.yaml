# flexstereo wing model (baseline prior), written by `flexstereo calib`
frames: T_i1_i2 (rig 1 <- rig 2), local error q = q_mu * Exp(dtheta)
T_mu:
  p: [0, -3, 0.0134]
  q: [1, 0, 0, 0]
sigma_rot_rad: [0.001, 0.001, 0.001]
sigma_pos_m: [0.001, 0.001, 0.001]
variance_inflation: 1.1
num_samples: 0

# The wing model (paper: "Establishing a Wing Model"): mean relative rig pose and per-axis standard
# deviations of the local deviation, q = q_mu * Exp(delta_theta), p = p_mu + delta_p, optionally with
# the axes' correlations: Sigma_c = diag(sigma) * correlation * diag(sigma).
# Published latched (reliable + transient-local), like /tf_static.
std_msgs/Header header                     # stamp = when the prior was identified; frame_id = parent_frame
string parent_frame                        # frame of rig 1, e.g. "i1"
string child_frame                         # frame of rig 2, e.g. "i2"
geometry_msgs/Transform mean_i1_i2         # T_mu: mean pose of rig 2 in rig 1
float64[3] sigma_rot_rad                   # sigma of delta_theta about x, y, z [rad], inflation applied
float64[3] sigma_pos_m                     # sigma of delta_p along x, y, z [m], inflation applied
float64 variance_inflation                 # factor already applied to the variances (paper: 1.1)
uint32 num_samples                         # number of poses the prior was identified from
geometry_msgs/Transform transform_i1_c1    # camera 1 in rig 1 (fixed extrinsic T_i1_c1)
geometry_msgs/Transform transform_i2_c2    # camera 2 in rig 2 (fixed extrinsic T_i2_c2)
uint8 imus                                 # IMUs of the rig: 2 (one per camera), 1 (both cameras share it: i1 = i2, mean_i1_i2 near identity), 0 (none: i1 = c1, i2 = c2)
float64[36] correlation                  # row-major 6x6 over [delta_theta, delta_p], unit diagonal; all zero = identity (the paper's diagonal model)
# Second-order terms of the model, all empty when it has none. Each axis quadratic_axes[k] (0..5 over
# [delta_theta, delta_p]) follows the regressors' deviations u_i = delta[quadratic_regressors[i]] /
# quadratic_scale[i]: delta_k = c_k . [1, u_i, u_i u_j (i <= j)] + N(0, quadratic_residual_sigma[k]^2).
uint8[] quadratic_axes
uint8[] quadratic_regressors
float64[] quadratic_scale
float64[] quadratic_coeffs                 # row-major, one row of 1 + n + n (n + 1) / 2 per axis (n regressors)
float64[] quadratic_residual_sigma         # [rad or m], inflation applied
float64[] quadratic_residual_correlation   # row-major, 6 per axis: the residual's correlation with each axis of delta, the terms subtracted (1 on its own axis); empty = independent residuals

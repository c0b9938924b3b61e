# The filter's estimate of the time-varying relative pose ("baseline") of the two rigs.
# Poses: pose_a_b is frame b expressed in frame a (x_a = R_a_b x_b + p_a_b), i.e. the paper's T_a_b.
# Covariances: row-major 6x6 over [x y z rx ry rz] (ROS order: position first, then the local rotation
# error delta_theta in rad, q = q_hat * Exp(delta_theta)); units m^2, m*rad, rad^2.

# sources: bitmask of what contributed since the previous estimate
uint8 IMU1=1
uint8 IMU2=2
uint8 VISION=4
uint8 PRIOR=8

# status: filter health (a zero-initialized message reads UNINITIALIZED)
uint8 UNINITIALIZED=0
uint8 OK=1
uint8 DEGRADED=2
uint8 RESET=3

# mode: which measurements the filter is configured to use
string MODE_FIXED=fixed
string MODE_VISUAL_PRIOR=visual_prior
string MODE_IMU_PRIOR=imu_prior
string MODE_FULL=full

std_msgs/Header header                    # stamp = estimate time; frame_id = "c1"
geometry_msgs/PoseWithCovariance pose_c1_c2  # camera 2 in camera 1 (T_c1_c2 = T_c1_i1 T_i1_i2 T_i2_c2)
geometry_msgs/PoseWithCovariance pose_i1_i2  # rig 2 in rig 1: the filter state T_i1_i2
geometry_msgs/Vector3 v                   # velocity of rig 2 relative to rig 1, expressed in i1 [m/s]
geometry_msgs/Vector3 omega_i1            # angular rate of rig 1, in i1 [rad/s]
geometry_msgs/Vector3 omega_i2            # angular rate of rig 2, in i2 [rad/s]
uint8 sources                             # bitmask of IMU1, IMU2, VISION, PRIOR
uint8 status                              # UNINITIALIZED, OK, DEGRADED or RESET
float64 nis_vision                        # normalized innovation squared of the last vision update
float64 max_sigma_rot_rad                 # largest rotation standard deviation of pose_i1_i2 [rad]
float64 max_sigma_pos_m                   # largest position standard deviation of pose_i1_i2 [m]
uint32 imu_rejected                       # IMU updates rejected by the gate since start
uint32 vision_rejected                    # vision updates rejected by the gate since start
uint32 resets                             # filter resets since start
string mode                               # one of the MODE_* strings

# One 5-point relative-pose measurement between the cameras (rotation + translation direction; vision
# has no scale) and whether the prior gate accepted it.

uint8 ACCEPTED=0
uint8 REJECTED_GATE=1      # consistent pose but outside the prior/filter gate
uint8 FEATURE_POOR=2       # too few features, matches or inliers
uint8 DEGENERATE=3         # degenerate geometry (e.g. pure rotation, planar ambiguity)
uint8 INVALID_INPUT=4      # bad images or calibration

std_msgs/Header header                     # stamp = processing time; frame_id = "c1"
builtin_interfaces/Time stamp_pair         # capture stamp of the image pair this was measured on
geometry_msgs/Quaternion q_c1_c2           # rotation of camera 2 into camera 1 (Hamilton)
geometry_msgs/Vector3 t_dir_c1_c2          # unit translation direction of c2 in c1
float64[36] covariance                     # row-major 6x6 over [t_dir x y z, rx ry rz] (ROS order)
uint32 num_features_left
uint32 num_features_right
uint32 num_matches
uint32 num_inliers
uint8 status                               # ACCEPTED, REJECTED_GATE, FEATURE_POOR, DEGENERATE, INVALID_INPUT
float64[6] gate_ratio                      # per-axis |innovation| / gate threshold [x y z rx ry rz]; > 1 fails
geometry_msgs/Pose pose_i1_i2              # MAP fusion of the vision solution with the prior, in rig frames
float64[36] pose_i1_i2_covariance          # row-major 6x6 over [x y z rx ry rz]
geometry_msgs/Pose pose_i1_i2_vision       # the vision solution alone in rig frames (|p| = prior's |p_mu|)
float64[36] pose_i1_i2_vision_covariance   # its covariance (huge along the baseline: no scale from vision)

Pose pose
# Row-major 6x6 covariance over (x, y, z, rotation about X, rotation about Y, rotation about Z).
float64[36] covariance

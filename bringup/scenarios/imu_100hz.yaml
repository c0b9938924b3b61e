# The paper's IMU rate.
imu: {rate_hz: 100}

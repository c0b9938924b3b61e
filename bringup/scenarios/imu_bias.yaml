# Real IMUs: a turn-on bias per IMU and axis (ADIS16448-like after factory calibration: about
# 0.2 deg/s and 0.03 m/s^2, 1 sigma) plus the in-run bias random walk.
imu: {gyro_turn_on_bias: 0.0035, accel_turn_on_bias: 0.03, bias_random_walk: true}

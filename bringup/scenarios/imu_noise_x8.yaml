# IMU white noise x8 in density (x64 in variance); tell the filter with --imu-noise-scale or its densities.
imu: {noise_scale: 8}

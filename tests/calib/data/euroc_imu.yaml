# Kalibr imu.yaml layout with the EuRoC MAV ADIS16448 figures (EuRoC mav0/imu0/sensor.yaml):
# continuous-time noise densities and random walks.
rostopic: /imu0
update_rate: 200.0                     # Hz
accelerometer_noise_density: 2.0e-3    # m/s^2/sqrt(Hz)
accelerometer_random_walk: 3.0e-3      # m/s^3/sqrt(Hz)
gyroscope_noise_density: 1.6968e-04    # rad/s/sqrt(Hz)
gyroscope_random_walk: 1.9393e-05      # rad/s^2/sqrt(Hz)

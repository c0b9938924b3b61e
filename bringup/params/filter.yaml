# RelativeEkf (flexstereo_filter), see docs/filter.md. SI units.
mode: full                    # fixed | visual_prior | imu_prior | full
imu:
  rate_hz: 200.0              # nominal rate (simulator default); R = density^2 / dt with dt tracked from the stamps
  gyro_noise_density: 3.5e-4  # rad/s/sqrt(Hz)  (paper: ADIS16448 variance 1.225e-7)
  accel_noise_density: 4.0e-3 # m/s^2/sqrt(Hz)  (paper: variance 1.6e-5)
  max_angular_rate: 17.0      # rad/s; a larger component is a saturated/absurd sample
  max_specific_force: 176.0   # m/s^2 (18 g)
  gyro_bias_random_walk: 3.9e-5   # rad/s^2/sqrt(Hz), ONE IMU (Kalibr gyroscope_random_walk; ADIS16448)
  accel_bias_random_walk: 6.0e-3  # m/s^3/sqrt(Hz), ONE IMU (Kalibr accelerometer_random_walk)
bias:                         # relative bias states: IMU 2's readings relative to IMU 1's (docs/filter.md)
  estimate: auto              # auto: on in full mode (vision makes them observable), off otherwise; true | false (false: the paper's 22 states)
  init_sigma_gyro: 0.01       # rad/s, turn-on bias difference of the two gyros (1 sigma)
  init_sigma_accel: 0.1       # m/s^2, turn-on bias difference of the two accelerometers
  hold_without_vision_s: 1.0  # full mode: no vision for this long holds the bias estimate (Schmidt) until it returns; 0: never
process_noise:                # random walks of omega and a: wing/aircraft dynamics, NOT sensor noise
  omega_model: independent    # independent: omega_i1, omega_i2 two walks; common_mode: omega_i2 = C^T omega_i1 + omega_rel (z and NRMSE better, pitch/yaw/x not: docs/filter.md "Rate model")
  omega_random_walk: 0.3      # rad/s/sqrt(s), independent: each rate; chosen on tuning flights 101-103 at 100 and 200 Hz (docs/filter.md)
  omega_common_random_walk: 2.0   # rad/s/sqrt(s), common_mode: the rate both tips share (frame i1); it never reaches q_i1_i2
  omega_rel_random_walk: [0.1, 3.0, 3.0]  # rad/s/sqrt(s), common_mode: the wing's flex rate per axis of frame i2 (x: bending); tuning flights 101-103
  accel_random_walk: 2.0      # m/s^2/sqrt(s)
init:                         # q, p start at T_mu with Sigma_c
  sigma_omega: 0.05           # rad/s   (omega from the first sample of each IMU)
  sigma_velocity: 0.5         # m/s     (v = 0; flapping tips reach ~0.5 m/s)
  sigma_accel: 0.5            # m/s^2   (a from the first sample of each IMU)
prior:
  rate_hz: 20.0               # information rate: one (T_mu, Sigma_c) measurement per 1/rate_hz (imu_prior and full)
  every_sample: true          # spread it over every IMU stamp (R scaled by 1/(rate_hz*interval)); false: apply at rate_hz
  covariance_scale: 1.0       # R_prior = Sigma_c * scale
  robust_nis: 4.0             # per principal direction of Sigma_c: 1-dof NIS above this (2 sigma) inflates that direction of R by NIS/4 (Huber): gusts are not sensor outliers
  adapt_time_s: 3.0           # covariance matching: per principal direction, variance = max(calibrated, <r^2> - P) averaged over this long (0 = off)
  adapt_attack_time_s: 1.1    # ... but a rising <r^2> over this long: a gust widens the prior fast, the calm narrows it over adapt_time_s
  adapt_max_scale: 100.0      # ... at most this multiple of the calibrated variance
  adapt_min_scale: 0.375      # ... at least this multiple: calm air narrows the calibrated spread (tuning flights 101-103: calm and gust NEES equally far inside their band, docs/filter.md)
visual_prior:
  hold_s: 0.5                 # a pair without a vision solution holds the last one up to this age (covariance grown by age/hold_s x the prior's), then the prior; 0: the prior at once
timing:
  merge_timeout_s: 0.05       # wait at most this long for the other IMU stream
  imu_silent_timeout_s: 0.1   # an IMU quiet this long is reported silent (DEGRADED)
  max_time_jump_s: 1.0        # samples this far ahead of the newest are rejected...
  resync_samples: 10          # ...unless this many consecutive ones agree (clock jump: reset)
  max_imu_gap_s: 0.5          # processing gap longer than this: reset to the prior
  max_propagation_step_s: 0.02
  history_s: 1.0              # state ring buffer: how late a vision measurement may arrive
  max_pending_measurements: 32
health:
  vision_nis_gate: 20.5       # chi^2(5) 99.9 %
  vision_rotation_nis_gate: 16.3  # chi^2(3) 99.9 %, rotation-only vision updates
  vision_use_direction: false # full mode: vision's 5-pt direction is biased beyond its covariance (docs/filter.md)
  max_consecutive_nis_rejects: 20
  degraded_consecutive_rejects: 3  # DEGRADED after this many vision rejections in a row (one is an outlier gated out)
  divergence_prior_nis: 200.0
  max_sigma_rot_rad: 0.2      # covariance bounds: beyond = diverged, reset to the prior
  max_sigma_pos_m: 0.5
  degraded_sigma_rot_rad: 0.02
  degraded_sigma_pos_m: 0.1
  source_window_s: 0.5

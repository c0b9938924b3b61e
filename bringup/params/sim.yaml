# flexstereo simulator defaults (identical to the built-in defaults; every key documented in docs/simulator.md
# and components/sim/include/flexstereo/sim/options.hpp). Units: SI, angles in degrees where the key says _deg.
seed: 1
duration_s: 180
physics_rate_hz: 1000
trajectory:
  speed_mps: 15
  altitude_m: 40
  altitude_amplitude_m: 4
  altitude_period_s: 45
  pitch_trim_deg: 2
  start_x_m: -225
  start_y_m: -140
  start_heading_deg: 0
  transition_s: 4
  legs:
    - {duration_s: 30, turn_rate_deg_s: 0}
    - {duration_s: 30, turn_rate_deg_s: 6}
    - {duration_s: 30, turn_rate_deg_s: 0}
    - {duration_s: 30, turn_rate_deg_s: 6}
wing:
  aircraft_mass_kg: 2.8
  wing_mass_kg: 0.4
  root_y_m: 0.1
  mid_y_m: 0.8
  tip_y_m: 1.5
  chord_m: 0.25
  roll_stiffness_nm_rad: 16
  roll_damping_ratio: 0.85
  pitch_stiffness_nm_rad: 12
  pitch_damping_ratio: 0.3
  force_offset_m: 0.05
disturbance:
  periodic_amplitude_n: 0.25
  periodic_frequency_hz: 1.5
  gust_mean_n: 1
  gust_sigma_n: 0.1
  gust_period_s: 8
  gust_duration_s: 0.4
  gust_start_s: 4
imu:
  rate_hz: 200
  gyro_noise_density: 0.00035
  accel_noise_density: 0.004
  bias_random_walk: false
  gyro_turn_on_bias: 0        # rad/s, 1 sigma per axis, drawn once per IMU
  accel_turn_on_bias: 0       # m/s^2
  gyro_bias_random_walk: 3.8785e-05
  accel_bias_random_walk: 0.006
  noise_scale: 1
  gravity_mps2: 9.81
camera:
  enabled: true
  rate_hz: 20
  width: 720
  height: 480
  focal_px: 500
  baseline_m: 3
  toe_in_deg: 8
  tilt_down_deg: 32
  write_depth: true
  pixel_noise_sigma: 1
  footprint_anisotropy: 0.5
  exposure_s: [0, 0]              # per camera [s], stamped at mid-exposure; > 0 renders motion blur
  motion_blur_samples_per_px: 1   # sub-exposure views per pixel of the longest streak
  motion_blur_max_samples: 15     # at most this many views per image (cost)
scene:
  terrain_half_extent_m: 2000
  terrain_cell_m: 10
  horizon_extent_m: 30000
  relief_amplitude_m: 18
  relief_wavelength_m: 700
  num_villages: 8
  buildings_per_village: 25
  num_towers: 25
  num_poles: 120
  num_forests: 14
  trees_per_forest: 150
  scatter_radius_m: 900
  max_object_top_m: 36
  sun_azimuth_deg: 135
  sun_elevation_deg: 45
  lake_radius_m: 0           # flat water of this radius (feature-poor frames); 0: none
  lake_center_m: [0, 0]
  lake_shore_m: 40

#pragma once
// Every simulator parameter, with documented defaults (bringup/params/sim.yaml lists them all).
// Loaded with ConfigNode (unknown keys and bad ranges fail naming the key) and written back verbatim
// to DIR/sim_config.yaml so that a dataset records exactly how it was made.
#include <cstdint>
#include <string>
#include <vector>

#include "flexstereo/common/config.hpp"

namespace flexstereo::sim {

/// One leg of the flight plan: constant turn rate (0 = straight) for a duration.
struct Leg {
  double duration_s = 30.0;
  double turn_rate_deg_s = 0.0;  // > 0 turns left (counter-clockwise seen from above)
};

struct TrajectoryOptions {
  double speed_mps = 15.0;            // horizontal cruise speed
  double altitude_m = 40.0;           // mean height above the terrain datum (z = 0)
  double altitude_amplitude_m = 4.0;  // gentle sinusoidal climb/descent
  double altitude_period_s = 45.0;
  double pitch_trim_deg = 2.0;  // body nose-up attitude in level flight (angle of attack)
  double start_x_m = -225.0, start_y_m = -140.0, start_heading_deg = 0.0;
  double transition_s = 4.0;  // raised-cosine blend between the turn rates of two legs
  // Default: a racetrack (two 450 m straights, two 180° turns of radius ~143 m), flown repeatedly.
  std::vector<Leg> legs = {{30.0, 0.0}, {30.0, 6.0}, {30.0, 0.0}, {30.0, 6.0}};
};

/// Two-joint flexible wing per side (paper: root roll joint alpha, mid-wing pitch joint beta).
struct WingOptions {
  double aircraft_mass_kg = 2.8;  // documented only: the body follows the trajectory exactly
  double wing_mass_kg = 0.4;      // split evenly between the inner and the outer panel
  double root_y_m = 0.10;         // roll joint, from the centre line
  double mid_y_m = 0.80;          // pitch joint
  double tip_y_m = 1.50;          // rig (camera + IMU) at the tip: baseline 2 * tip_y_m
  double chord_m = 0.25;          // panel chord, for the pitch inertia
  double roll_stiffness_nm_rad = 16.0;
  double roll_damping_ratio = 0.85;
  double pitch_stiffness_nm_rad = 12.0;
  double pitch_damping_ratio = 0.3;
  double force_offset_m = 0.05;  // chordwise offset of the tip force ahead of the pitch axis
};

struct DisturbanceOptions {
  double periodic_amplitude_n = 0.25;  // F_p = a_p sin(2 pi f_p t), same phase on both tips
  double periodic_frequency_hz = 1.5;
  double gust_mean_n = 1.0;  // a_r ~ N(mean, sigma), drawn independently per side
  double gust_sigma_n = 0.1;
  double gust_period_s = 8.0;  // f_r = 1 / period
  double gust_duration_s = 0.4;
  double gust_start_s = 4.0;  // first gust onset
};

/// ADIS16448-like IMU. The paper's "variances" 1.225e-7 and 1.6e-5 are read as squared continuous-time
/// noise densities (RotorS' ADIS16448: 3.5e-4 rad/s/sqrt(Hz), 4.0e-3 m/s^2/sqrt(Hz)); the discrete
/// per-sample sigma is density * sqrt(rate_hz). See docs/simulator.md.
struct ImuOptions {
  double rate_hz = 200.0;
  double gyro_noise_density = 3.5e-4;   // rad/s/sqrt(Hz)
  double accel_noise_density = 4.0e-3;  // m/s^2/sqrt(Hz)
  bool bias_random_walk = false;
  // Turn-on bias: drawn once per IMU and axis, N(0, sigma^2), from the seed (0 = none). Real IMUs start
  // with one (ADIS16448: about 0.2 deg/s and 0.03 m/s^2 after its factory calibration).
  double gyro_turn_on_bias = 0.0;   // rad/s, 1 sigma
  double accel_turn_on_bias = 0.0;  // m/s^2, 1 sigma
  double gyro_bias_random_walk = 3.8785e-5;  // rad/s^2/sqrt(Hz) (RotorS ADIS16448)
  double accel_bias_random_walk = 6.0e-3;    // m/s^3/sqrt(Hz)
  double noise_scale = 1.0;                  // multiplies both densities (paper's sweep x1 ... x32)
  double gravity_mps2 = 9.81;
};

struct CameraOptions {
  bool enabled = true;  // false: IMU and ground truth only (--no-images)
  double rate_hz = 20.0;
  int width = 720, height = 480;
  double focal_px = 500.0;
  double baseline_m = 3.0;      // must equal 2 * wing.tip_y_m
  double toe_in_deg = 8.0;      // each camera turned towards the other (StereoRig::paper_default)
  double tilt_down_deg = 32.0;  // cameras pitched down in the fixed T_i_c so the ground fills the view
  bool write_depth = true;
  double pixel_noise_sigma = 1.0;     // additive Gaussian sensor noise [grey levels]
  double footprint_anisotropy = 0.5;  // texture filter width z/(f cos^a): 1 = isotropic max axis, 0 = min axis
  // Camera realism (off by default; bringup/scenarios/camera_realism.yaml turns it on).
  double gain[2] = {1.0, 1.0};         // per camera (left, right): exposure x gain relative to the scene
  double offset_grey[2] = {0.0, 0.0};  // per camera black-level offset [grey levels]
  double vignetting = 0.0;             // brightness lost at the image corners (quadratic in radius), 0..0.9
  // Exposure time per camera [s], the frame stamped at its middle; > 0 blurs each image along the rig's
  // true motion during it (Renderer, CameraMotion). 0: an instant.
  double exposure_s[2] = {0.0, 0.0};
  double motion_blur_samples_per_px = 1.0;  // sub-exposure views per pixel of the longest streak
  int motion_blur_max_samples = 15;         // cost cap: at most this many views per image
  // Lens distortion rendered into both images (and written to sensor.yaml, so the pipeline must undo it).
  std::string distortion_model = "none";  // none | radtan | equidistant
  std::vector<double> distortion_coefficients;  // OpenCV order (radtan k1 k2 p1 p2 [k3]; equidistant k1..k4)
};

struct SceneOptions {
  double terrain_half_extent_m = 2000.0;  // detailed terrain square around the origin
  double terrain_cell_m = 10.0;
  double horizon_extent_m = 30000.0;  // flat far ring out to here
  double relief_amplitude_m = 18.0;   // hills
  double relief_wavelength_m = 700.0;
  int num_villages = 8;
  int buildings_per_village = 25;
  int num_towers = 25;
  int num_poles = 120;
  int num_forests = 14;
  int trees_per_forest = 150;
  double scatter_radius_m = 900.0;  // objects are placed within this radius of the track centre
  double max_object_top_m = 36.0;   // no object reaches above this height: the aircraft never hits one
  double sun_azimuth_deg = 135.0, sun_elevation_deg = 45.0;
  // A lake (feature-poor frames): flat water of this radius around lake_center_m (x, y in w), its
  // level the relief's at the centre, the terrain rising back to the relief over lake_shore_m; no
  // objects stand in it. 0: no lake.
  double lake_radius_m = 0.0;
  double lake_center_m[2] = {0.0, 0.0};
  double lake_shore_m = 40.0;
};

struct SimOptions {
  uint64_t seed = 1;
  double duration_s = 180.0;
  double physics_rate_hz = 1000.0;  // RK4 integration; IMU and camera rates must divide it
  TrajectoryOptions trajectory;
  WingOptions wing;
  DisturbanceOptions disturbance;
  ImuOptions imu;
  CameraOptions camera;
  SceneOptions scene;

  /// Reads every key (all optional: missing = the value in `base`) and checks ranges; ConfigError
  /// names the key.
  static SimOptions from_config(const ConfigNode& c, const SimOptions& base);
  static SimOptions from_config(const ConfigNode& c) { return from_config(c, SimOptions{}); }
  /// Loads a file and rejects unknown keys.
  static SimOptions load(const std::string& path);
  /// A scenario: the keys of `path` replace those of *this (an overlay; unknown keys are errors).
  SimOptions overlay(const std::string& path) const;
  /// The complete configuration as YAML (what sim_config.yaml holds); from_config(to_yaml()) == *this.
  std::string to_yaml() const;
};

}  // namespace flexstereo::sim

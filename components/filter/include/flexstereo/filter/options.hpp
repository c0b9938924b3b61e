#pragma once
// RelativeEkf parameters (defaults documented in bringup/params/filter.yaml and docs/filter.md).
#include <string>

#include "flexstereo/common/camera.hpp"
#include "flexstereo/common/config.hpp"

namespace flexstereo::filter {

/// The paper's comparison: fixed (prior mean only), visual_prior (MAP-fused vision measurement, held),
/// imu_prior (IMU + prior pseudo-measurement; vision ignored), full (IMU + vision + prior); and
/// imu_only (the two IMUs alone, no prior, no vision: the paper's diverging baseline, for comparison).
enum class Mode { kFixed, kVisualPrior, kImuPrior, kFull, kImuOnly };
const char* to_string(Mode m);
Mode mode_from_string(const std::string& s);  // throws std::invalid_argument naming the value
/// imu_prior, full and imu_only run on two IMUs, one on each camera rig.
bool needs_two_imus(Mode m);
/// What a mode fuses, for reports: "prior", "prior + vision", "prior + IMU 1 + IMU 2", ...
const char* sources_of(Mode m);
/// The mode a rig runs: `requested` ("auto": full with two IMUs, visual_prior otherwise). Throws
/// ConfigError naming the mode and the rig's IMUs when the rig cannot feed it.
Mode mode_for_rig(const std::string& requested, RigImus imus);

struct RelativeEkfOptions {
  Mode mode = Mode::kFull;

  // IMU white noise (per-sample variance R = density^2 / dt, dt tracked from the stamps; imu_rate_hz
  // is the starting guess and sizes the history ring) and plausibility limits.
  double imu_rate_hz = 200.0;
  double gyro_noise_density = 3.5e-4;   // rad/s/sqrt(Hz)   (paper: variance 1.225e-7)
  double accel_noise_density = 4.0e-3;  // m/s^2/sqrt(Hz)   (paper: variance 1.6e-5)
  double max_angular_rate = 17.0;       // rad/s, beyond = saturated (ADIS16448 +-1000 deg/s)
  double max_specific_force = 176.0;    // m/s^2, beyond = saturated (ADIS16448 +-18 g)
  // Bias random walks of ONE IMU (Kalibr's gyroscope_random_walk / accelerometer_random_walk); the
  // relative bias states walk with the sum of both IMUs' PSDs.
  double gyro_bias_random_walk = 3.9e-5;   // rad/s^2/sqrt(Hz)
  double accel_bias_random_walk = 6.0e-3;  // m/s^3/sqrt(Hz)

  // Relative bias states (IMU 2 relative to IMU 1). Off: the paper's 22-state filter exactly. Auto: on
  // in full mode, where vision makes them observable; off in imu_prior, where only the prior's
  // sigma_roll (~2 deg) constrains a roll-rate bias, so a bias state would wander with the wing's slow
  // deviations from its mean (docs/filter.md, "Bias states", has both measured).
  enum class BiasEstimation { kAuto, kOn, kOff };
  BiasEstimation bias_estimation = BiasEstimation::kAuto;
  bool biases_estimated() const {
    return bias_estimation == BiasEstimation::kOn || (bias_estimation == BiasEstimation::kAuto && mode == Mode::kFull);
  }
  double init_sigma_gyro_bias = 0.01;   // rad/s, turn-on bias difference of the two gyros (1 sigma)
  double init_sigma_accel_bias = 0.1;   // m/s^2, turn-on bias difference of the two accelerometers
  // Full mode without vision for longer than this (a lake, haze, a blinded camera): the bias states
  // are held (Schmidt "consider" states: estimate kept, covariance exact) until vision returns, since
  // only vision makes them observable; the prior alone would pull them after the wing's slow flex.
  // 0 never holds them.
  double bias_hold_without_vision_s = 1.0;

  // Random walks of omega and a: how fast the wing/aircraft motion changes, NOT sensor noise.
  double omega_random_walk = 0.3;   // rad/s/sqrt(s), each rate on its own (independent model)
  double accel_random_walk = 2.0;   // m/s^2/sqrt(s)
  // Common-mode model: both tips turn with the fuselage, omega_i2 = C^T omega_i1 + omega_rel. The shared
  // part walks with omega_common_random_walk (frame i1) and never reaches q; the wing's flex rate
  // omega_rel walks with its own density per axis of frame i2 (x: the bending axis). Off (default):
  // omega_i1 and omega_i2 independent walks of omega_random_walk each. On, z and the NRMSE improve but
  // pitch, yaw and x do not (worse in gusts): docs/filter.md, "Rate model".
  bool omega_common_mode = false;
  double omega_common_random_walk = 2.0;                // rad/s/sqrt(s)
  Vec3 omega_rel_random_walk = Vec3(0.1, 3.0, 3.0);    // rad/s/sqrt(s), frame i2

  // Initial covariance (q, p from the prior's Sigma_c).
  double init_sigma_omega = 0.05;   // rad/s, omega initialised from the first sample of each IMU
  double init_sigma_velocity = 0.5; // m/s, v = 0 (wing-tip flapping reaches ~0.5 m/s)
  double init_sigma_accel = 0.5;    // m/s^2, a initialised from the first sample of each IMU

  // Prior pseudo-measurement (T_mu, Sigma_c * covariance_scale) worth one measurement per 1/rate_hz of
  // filter time: applied at that rate, or (every_sample) at every IMU stamp with R scaled by
  // 1 / (rate_hz * interval), the same information per second without the drift between updates.
  double prior_rate_hz = 20.0;
  bool prior_every_sample = true;
  double prior_robust_nis = 4.0;  // per principal direction of Sigma_c: NIS above this inflates that
                                  // direction of R by NIS/this (Huber; 0 = off)
  double prior_covariance_scale = 1.0;
  // Covariance matching per principal direction of Sigma_c: the prior's variance along direction k
  // becomes max(lambda_k, <r_k^2> - P_kk), <.> an average over adapt_time_s of filter time, at most
  // adapt_max_scale * lambda_k. A day gustier than the calibration flight widens the prior where the
  // wing really moves more, so the estimate's covariance stays honest (0 = off).
  double prior_adapt_time_s = 3.0;
  // The average follows a rising r_k^2 over this shorter time (0 = adapt_time_s): a gust widens the
  // prior within a fraction of a second, the calm after it narrows it again over adapt_time_s.
  double prior_adapt_attack_time_s = 0.0;
  double prior_adapt_max_scale = 100.0;
  double prior_adapt_min_scale = 1.0;  // matched variance never below this multiple of the calibrated one
  // visual_prior: a pair without a vision solution (rejected, too few features) holds the last vision
  // measurement up to this age, its covariance grown by age/hold_s of the prior's, instead of falling
  // back to the prior mean at once; older, the prior (0 = always the prior).
  double visual_hold_s = 0.5;

  // Time handling.
  double merge_timeout_s = 0.05;       // wait at most this long for the other IMU before processing
  double imu_silent_timeout_s = 0.1;   // an IMU quieter than this is reported silent (DEGRADED)
  double max_time_jump_s = 1.0;        // a sample this far ahead of the newest accepted one is rejected
  int resync_samples = 10;             // ...unless this many consecutive ones agree: then re-sync + reset
  double max_imu_gap_s = 0.5;          // a processing gap longer than this resets to the prior
  double max_propagation_step_s = 0.02;  // longer gaps are propagated in sub-steps
  double history_s = 1.0;              // state/IMU ring buffer for late vision measurements
  int max_pending_measurements = 32;

  // Gates and health.
  double vision_nis_gate = 20.5;        // chi^2(5) 99.9 %: rotation + 2-D direction residual
  double vision_rotation_nis_gate = 16.3;  // chi^2(3) 99.9 %: when only the rotation is used
  /// Full mode: also update on vision's translation direction. Measured on the simulator, the 5-point
  /// direction over ~150 m scenes is biased (near-planar ground) beyond its covariance and worsens z
  /// (docs/filter.md), so the default uses vision's rotation only; the scale/z come from IMUs + prior.
  bool vision_use_direction = false;
  int max_consecutive_nis_rejects = 20; // then the filter is assumed wrong: reset (0 = never)
  /// This many vision measurements rejected in a row mark the estimate DEGRADED (until one is accepted).
  /// One rejection is the 99.9 % gate removing an outlier, which it is for; a run of them says vision
  /// and the filter disagree. With an outlier rate p, k in a row happen by chance with p^k.
  int degraded_consecutive_rejects = 3;
  /// A prior NIS above divergence_prior_nis for longer than divergence_prior_hold_s means diverged
  /// (reset). A short excursion is a gust flexing the wing beyond the calm-day model, not divergence.
  double divergence_prior_nis = 200.0;
  double divergence_prior_hold_s = 5.0;
  double max_sigma_rot_rad = 0.2;       // covariance bound: above = diverged, reset
  double max_sigma_pos_m = 0.5;
  double degraded_sigma_rot_rad = 0.02; // above = DEGRADED
  double degraded_sigma_pos_m = 0.1;
  double source_window_s = 0.5;         // a source counts in Estimate::sources if used this recently

  /// Keys absent from `c` keep `base`'s values, so a file can overlay another (see overlay()).
  static RelativeEkfOptions from_config(const ConfigNode& c, const RelativeEkfOptions& base);
  static RelativeEkfOptions from_config(const ConfigNode& c) { return from_config(c, RelativeEkfOptions{}); }
  static RelativeEkfOptions load(const std::string& path);
  /// These options with the keys of the YAML file at `path` on top (e.g. `flexstereo calib import-kalibr`'s
  /// filter_imu.yaml, or `imu: {noise_scale: 2}`); unknown keys fail naming the file.
  RelativeEkfOptions overlay(const std::string& path) const;
  /// Multiplies the IMU's white-noise densities and bias random walks by k (a noisier IMU of the same
  /// kind; the simulator's `imu.noise_scale` scales the same four figures). The YAML key
  /// `imu.noise_scale` applies it to the densities of the file it is in (or inherits).
  void scale_imu_noise(double k);
  /// Throws std::invalid_argument naming the field when inconsistent.
  void validate() const;
  std::string to_string() const;
};

}  // namespace flexstereo::filter

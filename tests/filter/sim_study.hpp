#pragma once
// The filter on simulated flights without rendering, for tests and the filter_study tool: a flight
// (SimOptions + scenario overlays), the wing prior from a separate calibration flight, the filter in a
// mode, optionally with synthetic vision rotations (truth ⊗ Exp(n), n ~ N(0, sigma²), delivered late
// like the vision stage's), and the per-axis errors, NEES and the relative-bias error.
#include <string>
#include <vector>

#include "flexstereo/filter/run.hpp"
#include "flexstereo/sim/options.hpp"

namespace flexstereo::filter::study {

struct Flight {
  sim::SimOptions options;
  std::vector<ImuSample> imu;             // both rigs, time order
  std::vector<int64_t> t_ns;              // truth stamps (IMU stamps)
  std::vector<Pose> T_i1_i2;              // truth at t_ns
  std::vector<Vec3> b_gyro, b_accel;      // true relative biases (b2 - R_i2_i1 b1) at t_ns
};

/// Simulates IMU + truth only (no images).
Flight simulate(const sim::SimOptions& o);
/// The wing prior identified from a calibration flight (calib defaults, skip_initial_s applied;
/// `correlated`: with the axes' correlations).
BaselinePrior calibration_prior(const sim::SimOptions& calibration_flight, bool correlated,
                                const std::string& calib_params = "");

struct SyntheticVision {
  double sigma_rot_rad = 0.0;  // 0: no vision measurements
  double rate_hz = 20.0;
  double outlier_fraction = 0.0;  // fraction replaced by a 3-degree error (the gate must catch them)
  uint64_t seed = 1;
};
std::vector<RelativePoseMeasurement> synthetic_vision(const Flight& f, const BaselinePrior& prior,
                                                      const SyntheticVision& v);

struct Result {
  Vec6 rmse = Vec6::Zero();        // [roll pitch yaw (rad), x y z (m)] of the local error
  double nees_mean = 0.0;          // 6-dof NEES of the pose
  double nees_rot_mean = 0.0;      // 3-dof, rotation block
  Vec6 nees_axis = Vec6::Zero();   // mean d_k^2 / P_kk per axis (1 when consistent): which axis is off
  double bias_gyro_rmse = 0.0, bias_accel_rmse = 0.0;  // |b_hat - b_true| RMS over the last half
  // Median of |d ⊘ sigma~| / sqrt(6), sigma~ the flight's true per-axis deviation sigma floored as in
  // eval.yaml (docs/evaluation.md, "Normalised RMSE").
  double nrmse_median = 0.0;
  size_t n = 0;
  Diagnostics diag;
};
/// Errors over the estimates after skip_s (the filter's convergence time excluded); the NRMSE floors
/// of the true sigma are eval.yaml's.
Result evaluate(const Flight& f, const std::vector<Estimate>& est, double skip_s, double sigma_floor_rot_rad = 1e-4,
                double sigma_floor_pos_m = 1e-4);

}  // namespace flexstereo::filter::study

#pragma once
// Aircraft with two flexible wings (paper "Simulation Environment"): the body flies the planned
// trajectory exactly; each wing has a root roll joint alpha (about body x) and a mid-wing pitch joint
// beta (about the wing's centre line), PD spring-dampers driven by the tip disturbance. The rigs
// (camera + IMU) sit at the tips. States are integrated with RK4 at physics_rate_hz; positions,
// velocities, accelerations and angular rates of each rig come from exact forward kinematics of that
// state, so the IMU readings are the true derivatives of the ground-truth poses.
#include <array>
#include <cstdint>
#include <vector>

#include "flexstereo/common/geometry.hpp"
#include "flexstereo/sim/options.hpp"

namespace flexstereo::sim {

/// One rig at one instant; w is the world (ENU, z up).
struct RigState {
  Pose T_w_i;
  Vec3 v_w = Vec3::Zero();               // velocity of the rig origin in w
  Vec3 a_w = Vec3::Zero();               // kinematic acceleration in w (gravity not included)
  Vec3 omega_i = Vec3::Zero();           // angular rate, rig frame
  Vec3 specific_force_i = Vec3::Zero();  // R_w_i^T (a_w - g_w): what a perfect accelerometer reads
};

struct FlightState {
  int64_t t_ns = 0;
  Pose T_w_b;                             // aircraft body
  RigState rig1, rig2;                    // left (+y) and right (-y) wing tips
  std::array<double, 2> alpha{}, beta{};  // joint angles [rad] of the left, right wing (tip up, nose up > 0)
};

class FlightModel {
 public:
  explicit FlightModel(const SimOptions& o);
  /// State at the current integration step (forward kinematics evaluated on demand).
  FlightState state() const;
  void step();
  int64_t step_index() const { return k_; }
  int64_t dt_ns() const { return dt_ns_; }
  /// Tip force [N] on side 0 (left) / 1 (right) at t_ns (periodic + gust).
  double tip_force(int side, int64_t t_ns) const;
  /// Stamps where the gust force switches on or off (the accelerations jump there).
  std::vector<int64_t> gust_edges_ns() const;

 private:
  struct Wing {
    double alpha = 0, alpha_dot = 0, beta = 0, beta_dot = 0;
  };
  using StateVec = Eigen::Matrix<double, 11, 1>;  // x, y, psi, 2 x (alpha, alpha_dot, beta, beta_dot)
  StateVec derivative(int64_t t_ns2 /* in half-ns */, const StateVec& s) const;
  void turn_rate(double t, double& r, double& r_dot, double& r_ddot) const;
  RigState rig_state(int side, const StateVec& s, int64_t t_ns) const;

  SimOptions o_;
  int64_t dt_ns_;
  int64_t k_ = 0;
  StateVec s_;
  std::vector<double> leg_start_;  // cumulative starts of one pass of the legs
  double plan_period_ = 0;
  std::vector<std::array<double, 2>> gust_magnitude_;
  double I_alpha_, c_alpha_, I_beta_, c_beta_, arm_alpha_;
};

}  // namespace flexstereo::sim

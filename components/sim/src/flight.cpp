#include "flexstereo/sim/flight.hpp"

#include <cmath>
#include <random>

namespace flexstereo::sim {
namespace {
constexpr double kDeg = M_PI / 180.0;
Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rot_z(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
}  // namespace

FlightModel::FlightModel(const SimOptions& o) : o_(o) {
  dt_ns_ = static_cast<int64_t>(std::llround(1e9 / o.physics_rate_hz));
  s_.setZero();
  s_(0) = o.trajectory.start_x_m;
  s_(1) = o.trajectory.start_y_m;
  s_(2) = o.trajectory.start_heading_deg * kDeg;
  double t = 0;
  for (const Leg& l : o.trajectory.legs) {
    leg_start_.push_back(t);
    t += l.duration_s;
  }
  plan_period_ = t;
  // Gust magnitudes: one draw per gust and side, in a fixed order, from the seed.
  std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ULL + 11);
  std::normal_distribution<double> n(o.disturbance.gust_mean_n, o.disturbance.gust_sigma_n);
  const int num_gusts = static_cast<int>(o.duration_s / o.disturbance.gust_period_s) + 2;
  for (int i = 0; i < num_gusts; ++i) {
    const double a = n(rng);
    gust_magnitude_.push_back({a, n(rng)});
  }
  // Panels of equal mass (half the wing each), uniform along the span.
  const auto& w = o.wing;
  const double m = 0.5 * w.wing_mass_kg, L1 = w.mid_y_m - w.root_y_m, L2 = w.tip_y_m - w.mid_y_m;
  I_alpha_ = m * (0.25 * L1 * L1 + L1 * L1 / 12.0) + m * (std::pow(L1 + 0.5 * L2, 2) + L2 * L2 / 12.0);
  I_beta_ = m * w.chord_m * w.chord_m / 12.0;
  c_alpha_ = 2.0 * w.roll_damping_ratio * std::sqrt(w.roll_stiffness_nm_rad * I_alpha_);
  c_beta_ = 2.0 * w.pitch_damping_ratio * std::sqrt(w.pitch_stiffness_nm_rad * I_beta_);
  arm_alpha_ = w.tip_y_m - w.root_y_m;
}

double FlightModel::tip_force(int side, int64_t t_ns) const {
  const auto& d = o_.disturbance;
  const double t = 1e-9 * double(t_ns);
  double f = d.periodic_amplitude_n * std::sin(2.0 * M_PI * d.periodic_frequency_hz * t);
  const int64_t start = std::llround(d.gust_start_s * 1e9), period = std::llround(d.gust_period_s * 1e9),
                dur = std::llround(d.gust_duration_s * 1e9);
  if (t_ns >= start) {
    const int64_t n = (t_ns - start) / period;
    if (t_ns - start - n * period < dur && n < static_cast<int64_t>(gust_magnitude_.size())) {
      f += gust_magnitude_[n][side];
    }
  }
  return f;
}

std::vector<int64_t> FlightModel::gust_edges_ns() const {
  const auto& d = o_.disturbance;
  std::vector<int64_t> out;
  for (size_t n = 0; n < gust_magnitude_.size(); ++n) {
    const int64_t on = std::llround((d.gust_start_s + n * d.gust_period_s) * 1e9);
    out.push_back(on);
    out.push_back(on + std::llround(d.gust_duration_s * 1e9));
  }
  return out;
}

void FlightModel::turn_rate(double t, double& r, double& r_dot, double& r_ddot) const {
  const auto& legs = o_.trajectory.legs;
  const double tc = std::fmod(t, plan_period_);
  size_t i = legs.size() - 1;
  while (i > 0 && leg_start_[i] > tc) --i;
  const double tau = tc - leg_start_[i];
  // The first leg of the first pass starts steady; every later leg blends in from its predecessor.
  const bool first = (t < plan_period_ && i == 0);
  const double prev = first ? legs[0].turn_rate_deg_s : legs[(i + legs.size() - 1) % legs.size()].turn_rate_deg_s;
  const double dr = (legs[i].turn_rate_deg_s - prev) * kDeg, T = o_.trajectory.transition_s;
  r = legs[i].turn_rate_deg_s * kDeg;
  r_dot = r_ddot = 0.0;
  if (tau < T) {
    const double x = tau / T;
    r = prev * kDeg + dr * 0.5 * (1.0 - std::cos(M_PI * x));
    r_dot = dr * 0.5 * M_PI / T * std::sin(M_PI * x);
    r_ddot = dr * 0.5 * M_PI * M_PI / (T * T) * std::cos(M_PI * x);
  }
}

FlightModel::StateVec FlightModel::derivative(int64_t t2, const StateVec& s) const {
  const double t = 0.5e-9 * double(t2);
  double r, rd, rdd;
  turn_rate(t, r, rd, rdd);
  StateVec d;
  const double V = o_.trajectory.speed_mps;
  d(0) = V * std::cos(s(2));
  d(1) = V * std::sin(s(2));
  d(2) = r;
  const auto& w = o_.wing;
  for (int side = 0; side < 2; ++side) {
    const int b = 3 + 4 * side;
    const double F = tip_force(side, t2 / 2);
    d(b + 0) = s(b + 1);
    d(b + 1) = (-w.roll_stiffness_nm_rad * s(b) - c_alpha_ * s(b + 1) + F * arm_alpha_) / I_alpha_;
    d(b + 2) = s(b + 3);
    d(b + 3) = (-w.pitch_stiffness_nm_rad * s(b + 2) - c_beta_ * s(b + 3) + F * w.force_offset_m) / I_beta_;
  }
  return d;
}

void FlightModel::step() {
  // Half-nanosecond clock so that the RK4 midpoint is exact in integers (gust edges stay on the grid).
  const int64_t t2 = 2 * k_ * dt_ns_, h2 = 2 * dt_ns_;
  const double h = 1e-9 * double(dt_ns_);
  const StateVec k1 = derivative(t2, s_);
  const StateVec k2 = derivative(t2 + h2 / 2, s_ + 0.5 * h * k1);
  const StateVec k3 = derivative(t2 + h2 / 2, s_ + 0.5 * h * k2);
  const StateVec k4 = derivative(t2 + h2, s_ + h * k3);
  s_ += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  ++k_;
}

RigState FlightModel::rig_state(int side, const StateVec& s, int64_t t_ns) const {
  const double t = 1e-9 * double(t_ns);
  const auto& tr = o_.trajectory;
  const double V = tr.speed_mps, g = o_.imu.gravity_mps2;
  double r, rd, rdd;
  turn_rate(t, r, rd, rdd);
  // Body: heading psi, constant trim pitch, coordinated-turn bank phi = -atan(V r / g) (left turn: left wing down).
  const double psi = s(2), theta = tr.pitch_trim_deg * kDeg, kk = g > 0 ? V / g : 0.0;
  const double den = 1.0 + kk * kk * r * r;
  const double phi = -std::atan(kk * r);
  const double phi_d = -kk * rd / den;
  const double phi_dd = -kk * rdd / den + 2.0 * kk * kk * kk * r * rd * rd / (den * den);
  const double Om = 2.0 * M_PI / tr.altitude_period_s, A = tr.altitude_amplitude_m;
  const Mat3 R_b = rot_z(psi) * rot_y(-theta) * rot_x(phi);
  const Vec3 e1 = rot_z(psi) * rot_y(-theta) * Vec3::UnitX();
  const Vec3 ez = Vec3::UnitZ();
  Vec3 omega = r * ez + phi_d * e1;
  Vec3 omega_dot = rd * ez + phi_dd * e1 + phi_d * (r * ez).cross(e1);
  Vec3 p(s(0), s(1), tr.altitude_m + A * std::sin(Om * t));
  Vec3 v(V * std::cos(psi), V * std::sin(psi), A * Om * std::cos(Om * t));
  Vec3 a(-V * r * std::sin(psi), V * r * std::cos(psi), -A * Om * Om * std::sin(Om * t));

  // Rigid offset d from the current frame origin: point kinematics.
  auto move = [&](const Vec3& d) {
    p += d;
    a += omega_dot.cross(d) + omega.cross(omega.cross(d));
    v += omega.cross(d);
  };
  // Revolute joint about unit axis u (world) with rate qd and acceleration qdd.
  auto joint = [&](const Vec3& u, double qd, double qdd) {
    omega_dot += u * qdd + omega.cross(u * qd);
    omega += u * qd;
  };
  const auto& w = o_.wing;
  const double sg = side == 0 ? 1.0 : -1.0;  // left wing at +y, right at -y
  const int b = 3 + 4 * side;
  const StateVec ds = derivative(2 * t_ns, s);
  move(R_b * Vec3(0, sg * w.root_y_m, 0));
  // Tip-up alpha: +x rotation lifts the left wing, -x the right one.
  joint(R_b * Vec3::UnitX() * sg, s(b + 1), ds(b + 1));
  const Mat3 R_1 = R_b * rot_x(sg * s(b));
  move(R_1 * Vec3(0, sg * (w.mid_y_m - w.root_y_m), 0));
  // Nose-up beta: rotation about -y of the wing panel.
  joint(-(R_1 * Vec3::UnitY()), s(b + 3), ds(b + 3));
  const Mat3 R_2 = R_1 * rot_y(-s(b + 2));
  move(R_2 * Vec3(0, sg * (w.tip_y_m - w.mid_y_m), 0));

  RigState rs;
  rs.T_w_i = Pose(Quat(R_2), p);
  rs.v_w = v;
  rs.a_w = a;
  rs.omega_i = R_2.transpose() * omega;
  rs.specific_force_i = R_2.transpose() * (a - Vec3(0, 0, -g));
  return rs;
}

FlightState FlightModel::state() const {
  FlightState fs;
  fs.t_ns = k_ * dt_ns_;
  const double t = 1e-9 * double(fs.t_ns);
  const auto& tr = o_.trajectory;
  double r, rd, rdd;
  turn_rate(t, r, rd, rdd);
  const double kk = o_.imu.gravity_mps2 > 0 ? tr.speed_mps / o_.imu.gravity_mps2 : 0.0;
  const Mat3 R_b = rot_z(s_(2)) * rot_y(-tr.pitch_trim_deg * kDeg) * rot_x(-std::atan(kk * r));
  const double Om = 2.0 * M_PI / tr.altitude_period_s;
  fs.T_w_b = Pose(Quat(R_b), Vec3(s_(0), s_(1), tr.altitude_m + tr.altitude_amplitude_m * std::sin(Om * t)));
  fs.rig1 = rig_state(0, s_, fs.t_ns);
  fs.rig2 = rig_state(1, s_, fs.t_ns);
  for (int side = 0; side < 2; ++side) {
    fs.alpha[side] = s_(3 + 4 * side);
    fs.beta[side] = s_(5 + 4 * side);
  }
  return fs;
}

}  // namespace flexstereo::sim

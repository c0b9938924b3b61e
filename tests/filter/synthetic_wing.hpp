#pragma once
// A small analytic flight for filter tests (until flexstereo_sim lands): an aircraft body moving and
// rotating sinusoidally, two wings each with a root roll joint and a mid-wing pitch joint flexing
// sinusoidally (1.5 Hz common mode + independent per-side components). Forward kinematics is exact
// (angles, rates and accelerations analytic), so omega and the specific force in each IMU frame
// satisfy the paper's relative kinematics exactly: p_dot = v - w1 x p, v_dot = C a2 - a1 - w1 x v.
#include <cmath>
#include <random>
#include <vector>

#include "flexstereo/common/measurements.hpp"
#include "flexstereo/filter/ekf_core.hpp"

namespace flexstereo::testing {

struct Sines {  // theta(t) = sum a_k sin(w_k t + phi_k)
  std::vector<double> a, w, phi;
  double f(double t) const { double s = 0; for (size_t k = 0; k < a.size(); ++k) s += a[k] * std::sin(w[k] * t + phi[k]); return s; }
  double d(double t) const { double s = 0; for (size_t k = 0; k < a.size(); ++k) s += a[k] * w[k] * std::cos(w[k] * t + phi[k]); return s; }
  double dd(double t) const { double s = 0; for (size_t k = 0; k < a.size(); ++k) s -= a[k] * w[k] * w[k] * std::sin(w[k] * t + phi[k]); return s; }
};

struct Kin {  // a frame in the world: orientation, position, and world-frame rates
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero(), w = Vec3::Zero(), alpha = Vec3::Zero();
};

// Child = parent, translated by d (parent frame), then rotated about axis u by theta.
inline Kin joint(const Kin& par, const Vec3& d, const Vec3& u, double th, double thd, double thdd) {
  Kin c;
  const Vec3 r = par.R * d;
  c.p = par.p + r;
  c.v = par.v + par.w.cross(r);
  c.a = par.a + par.alpha.cross(r) + par.w.cross(par.w.cross(r));
  const Vec3 uw = par.R * u;
  c.R = par.R * Eigen::AngleAxisd(th, u).toRotationMatrix();
  c.w = par.w + thd * uw;
  c.alpha = par.alpha + thdd * uw + par.w.cross(thd * uw);
  return c;
}

struct WingFlight {
  double speed = 20.0;
  Sines body_y{{3.0}, {0.3}, {0.0}}, body_z{{2.0}, {0.5}, {0.3}};
  Sines yaw{{0.2}, {0.2}, {0.0}}, pitch{{0.05}, {0.4}, {0.5}}, roll{{0.1}, {0.6}, {1.0}};
  // Left wing roll up-positive; right wing mirrored. Common 1.5 Hz mode + independent components.
  Sines roll1{{0.02, 0.006}, {2 * M_PI * 1.5, 2 * M_PI * 0.37}, {0.0, 0.4}};
  Sines roll2{{-0.02, -0.005}, {2 * M_PI * 1.5, 2 * M_PI * 0.29}, {0.0, 2.1}};
  Sines pitch1{{1.5e-4}, {2 * M_PI * 1.1}, {0.2}}, pitch2{{-1.2e-4}, {2 * M_PI * 0.9}, {1.3}};
  double root_y = 0.2, half_span = 0.65;
  Vec3 gravity_w{0.0, 0.0, -9.81};

  Kin body(double t) const {
    Kin b;
    b.p = Vec3(speed * t, body_y.f(t), body_z.f(t));
    b.v = Vec3(speed, body_y.d(t), body_z.d(t));
    b.a = Vec3(0.0, body_y.dd(t), body_z.dd(t));
    b = joint(b, Vec3::Zero(), Vec3::UnitZ(), yaw.f(t), yaw.d(t), yaw.dd(t));
    b = joint(b, Vec3::Zero(), Vec3::UnitY(), pitch.f(t), pitch.d(t), pitch.dd(t));
    return joint(b, Vec3::Zero(), Vec3::UnitX(), roll.f(t), roll.d(t), roll.dd(t));
  }
  Kin tip(double t, int rig) const {
    const double s = rig == 1 ? 1.0 : -1.0;
    const Sines& r = rig == 1 ? roll1 : roll2;
    const Sines& p = rig == 1 ? pitch1 : pitch2;
    Kin k = joint(body(t), Vec3(0, s * root_y, 0), Vec3::UnitX(), r.f(t), r.d(t), r.dd(t));
    k = joint(k, Vec3(0, s * half_span, 0), Vec3::UnitY(), p.f(t), p.d(t), p.dd(t));
    return joint(k, Vec3(0, s * half_span, 0), Vec3::UnitX(), 0.0, 0.0, 0.0);
  }
  /// The filter's true state at t.
  filter::EkfState truth(double t) const {
    const Kin k1 = tip(t, 1), k2 = tip(t, 2);
    filter::EkfState x;
    const Mat3 C = k1.R.transpose() * k2.R;
    x.q_i1_i2 = Quat(C).normalized();
    x.omega_i1 = k1.R.transpose() * k1.w;
    x.omega_i2 = k2.R.transpose() * k2.w;
    x.p_i1_i2 = k1.R.transpose() * (k2.p - k1.p);
    x.v_i1 = k1.R.transpose() * (k2.v - k1.v);
    x.a_i1 = k1.R.transpose() * (k1.a - gravity_w);
    x.a_i2 = k2.R.transpose() * (k2.a - gravity_w);
    return x;
  }
  Pose T_i1_i2(double t) const { const auto x = truth(t); return Pose(x.q_i1_i2, x.p_i1_i2); }
};

struct SyntheticData {
  std::vector<ImuSample> imu;  // both rigs, time ordered
  std::vector<RelativePoseMeasurement> vision;
  std::vector<Pose> gt_samples;  // T_i1_i2 at the rig-1 IMU stamps
};

struct SynthConfig {
  double duration_s = 20.0, imu_rate_hz = 100.0, image_rate_hz = 20.0;
  int64_t rig2_offset_ns = 0;              // rig-2 IMU stamps shifted against rig 1
  double gyro_density = 3.5e-4, accel_density = 4.0e-3;  // white noise, as the filter assumes
  double vision_sigma_rot = 1e-3, vision_sigma_pos = 3e-3;  // measurement covariance (diagonal)
  double prior_scale = 3.0;                 // |p| of measurements scaled to this (the prior's scale)
  unsigned seed = 1;
};

inline SyntheticData make_data(const WingFlight& f, const SynthConfig& c) {
  SyntheticData d;
  std::mt19937 rng(c.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto noise3 = [&](double s) { return Vec3(s * n01(rng), s * n01(rng), s * n01(rng)); };
  const double sg = c.gyro_density * std::sqrt(c.imu_rate_hz), sa = c.accel_density * std::sqrt(c.imu_rate_hz);
  const int n = static_cast<int>(c.duration_s * c.imu_rate_hz);
  const int64_t dt_ns = static_cast<int64_t>(std::llround(1e9 / c.imu_rate_hz));
  for (int k = 0; k < n; ++k) {
    for (int rig = 1; rig <= 2; ++rig) {
      const int64_t t_ns = 1000000000LL + k * dt_ns + (rig == 2 ? c.rig2_offset_ns : 0);
      const double t = t_ns * 1e-9;
      const Kin tip = f.tip(t, rig);
      ImuSample s;
      s.t_ns = t_ns;
      s.rig = rig == 1 ? RigId::kRig1 : RigId::kRig2;
      s.omega = tip.R.transpose() * tip.w + noise3(sg);
      s.specific_force = tip.R.transpose() * (tip.a - f.gravity_w) + noise3(sa);
      d.imu.push_back(s);
      if (rig == 1) d.gt_samples.push_back(f.T_i1_i2(t));
    }
  }
  std::stable_sort(d.imu.begin(), d.imu.end(), [](const ImuSample& a, const ImuSample& b) { return a.t_ns < b.t_ns; });
  Vec6 sig;
  sig << Vec3::Constant(c.vision_sigma_rot), Vec3::Constant(c.vision_sigma_pos);
  const int m = static_cast<int>(c.duration_s * c.image_rate_hz);
  const int64_t di_ns = static_cast<int64_t>(std::llround(1e9 / c.image_rate_hz));
  for (int k = 1; k < m; ++k) {
    RelativePoseMeasurement meas;
    meas.t_ns = 1000000000LL + k * di_ns + 3000000;  // image stamps between IMU stamps
    Vec6 delta;
    for (int i = 0; i < 6; ++i) delta(i) = sig(i) * n01(rng);
    Pose T = pose_perturb(f.T_i1_i2(meas.t_ns * 1e-9), delta);
    T.p *= c.prior_scale / T.p.norm();
    // A raw (unfused) vision solution; the same in both fields (the fused one is what visual_prior shows).
    meas.T_i1_i2 = meas.T_i1_i2_vision = T;
    meas.covariance = meas.covariance_vision = sig.cwiseAbs2().asDiagonal();
    meas.from_vision = true;
    meas.status = VisionStatus::kAccepted;
    d.vision.push_back(meas);
  }
  return d;
}

}  // namespace flexstereo::testing

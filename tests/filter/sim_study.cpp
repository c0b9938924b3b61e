#include "sim_study.hpp"

#include <algorithm>
#include <random>

#include "flexstereo/calib/wing_model.hpp"
#include "flexstereo/sim/simulator.hpp"

namespace flexstereo::filter::study {

Flight simulate(const sim::SimOptions& o_in) {
  sim::SimOptions o = o_in;
  o.camera.enabled = false;
  Flight f;
  f.options = o;
  sim::FlightSimulator simulator(o);
  sim::SimEvent ev;
  while (simulator.next(ev)) {
    if (!ev.has_imu) continue;
    f.imu.push_back(ev.imu1);
    f.imu.push_back(ev.imu2);
    f.t_ns.push_back(ev.t_ns);
    f.T_i1_i2.push_back(ev.truth.T_i1_i2);
    const Mat3 R_i2_i1 = ev.truth.T_i1_i2.q.conjugate().toRotationMatrix();
    f.b_gyro.push_back(simulator.imu_noise(1).gyro_bias() - R_i2_i1 * simulator.imu_noise(0).gyro_bias());
    f.b_accel.push_back(simulator.imu_noise(1).accel_bias() - R_i2_i1 * simulator.imu_noise(0).accel_bias());
  }
  return f;
}

BaselinePrior calibration_prior(const sim::SimOptions& o, bool correlated, const std::string& calib_params) {
  const Flight f = simulate(o);
  calib::CalibOptions co = calib_params.empty() ? calib::CalibOptions{} : calib::CalibOptions::load(calib_params);
  co.correlated = correlated;
  std::vector<Pose> samples;
  for (size_t i = 0; i < f.t_ns.size(); ++i) {
    if (f.t_ns[i] >= co.skip_initial_s * 1e9) samples.push_back(f.T_i1_i2[i]);
  }
  return calib::identify_prior(samples, co);
}

std::vector<RelativePoseMeasurement> synthetic_vision(const Flight& f, const BaselinePrior& prior,
                                                      const SyntheticVision& v) {
  std::vector<RelativePoseMeasurement> out;
  if (v.sigma_rot_rad <= 0.0) return out;
  std::mt19937_64 rng(v.seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int64_t period = static_cast<int64_t>(1e9 / v.rate_hz);
  int64_t next = f.t_ns.front() + period;
  for (size_t i = 0; i < f.t_ns.size(); ++i) {
    if (f.t_ns[i] < next) continue;
    next += period;
    Vec3 e(n(rng), n(rng), n(rng));
    e *= v.sigma_rot_rad;
    if (u(rng) < v.outlier_fraction) e = Vec3(n(rng), n(rng), n(rng)).normalized() * (3.0 * M_PI / 180.0);
    RelativePoseMeasurement m;
    m.t_ns = f.t_ns[i];
    m.from_vision = true;
    m.status = VisionStatus::kAccepted;
    const Pose& T = f.T_i1_i2[i];
    // Rotation measured; the direction is the truth's with |p| = |p_mu| and a loose covariance.
    m.T_i1_i2_vision = Pose((T.q * exp_so3(e)).normalized(), T.p.normalized() * prior.T_mu.p.norm());
    m.covariance_vision = Mat6::Zero();
    m.covariance_vision.block<3, 3>(0, 0) = Mat3::Identity() * v.sigma_rot_rad * v.sigma_rot_rad;
    m.covariance_vision.block<3, 3>(3, 3) = Mat3::Identity() * 1e-4;
    m.T_i1_i2 = m.T_i1_i2_vision;
    m.covariance = m.covariance_vision;
    out.push_back(m);
  }
  return out;
}

namespace {
// Per-axis sigma of the truth's deviation from its mean (local, around the first pose: 2 deg at most).
Vec6 true_deviation_sigma(const Flight& f, double floor_rot, double floor_pos) {
  Vec6 m = Vec6::Zero(), m2 = Vec6::Zero();
  for (const Pose& T : f.T_i1_i2) {
    const Vec6 d = pose_error(f.T_i1_i2.front(), T);
    m += d;
    m2 += d.cwiseAbs2();
  }
  const double n = static_cast<double>(f.T_i1_i2.size());
  const Vec6 sigma = (m2 / n - (m / n).cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  return sigma.cwiseMax((Vec6() << Vec3::Constant(floor_rot), Vec3::Constant(floor_pos)).finished());
}
}  // namespace

Result evaluate(const Flight& f, const std::vector<Estimate>& est, double skip_s, double sigma_floor_rot_rad,
                double sigma_floor_pos_m) {
  Result r;
  const Vec6 sigma = true_deviation_sigma(f, sigma_floor_rot_rad, sigma_floor_pos_m);
  std::vector<double> nrmse;
  Vec6 sq = Vec6::Zero(), nees_axis = Vec6::Zero();
  double nees = 0.0, nees_rot = 0.0, bg = 0.0, ba = 0.0;
  size_t j = 0, nb = 0;
  const int64_t t_skip = f.t_ns.front() + static_cast<int64_t>(skip_s * 1e9);
  const int64_t t_half = (f.t_ns.front() + f.t_ns.back()) / 2;
  for (const Estimate& e : est) {
    while (j < f.t_ns.size() && f.t_ns[j] < e.t_ns) ++j;
    if (j >= f.t_ns.size() || f.t_ns[j] != e.t_ns || e.t_ns < t_skip) continue;
    // The estimate's local error: q_true = q_est ⊗ Exp(d) (the covariance's convention).
    const Vec6 d = pose_error(e.T_i1_i2, f.T_i1_i2[j]);
    sq += d.cwiseAbs2();
    nrmse.push_back(d.cwiseQuotient(sigma).norm() / std::sqrt(6.0));
    nees_axis += d.cwiseAbs2().cwiseQuotient(e.covariance.diagonal());
    const Eigen::LDLT<Mat6> ldlt(e.covariance);
    nees += d.dot(ldlt.solve(d));
    nees_rot += d.head<3>().dot(e.covariance.block<3, 3>(0, 0).ldlt().solve(d.head<3>()));
    if (e.t_ns >= t_half) {
      bg += (e.b_gyro - f.b_gyro[j]).squaredNorm();
      ba += (e.b_accel - f.b_accel[j]).squaredNorm();
      ++nb;
    }
    ++r.n;
  }
  if (r.n == 0) return r;
  r.rmse = (sq / static_cast<double>(r.n)).cwiseSqrt();
  std::nth_element(nrmse.begin(), nrmse.begin() + nrmse.size() / 2, nrmse.end());
  r.nrmse_median = nrmse[nrmse.size() / 2];
  r.nees_mean = nees / r.n;
  r.nees_rot_mean = nees_rot / r.n;
  r.nees_axis = nees_axis / static_cast<double>(r.n);
  if (nb) {
    r.bias_gyro_rmse = std::sqrt(bg / nb);
    r.bias_accel_rmse = std::sqrt(ba / nb);
  }
  return r;
}

}  // namespace flexstereo::filter::study

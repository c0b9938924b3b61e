// RelativeEkf: construction, the public entry points, the IMU-driven processing loop and the outputs.
// Input gating (relative_ekf_gating.cpp), measurement updates (relative_ekf_updates.cpp), the
// out-of-sequence replay (relative_ekf_replay.cpp) and health (relative_ekf_health.cpp) are apart.
#include "flexstereo/filter/relative_ekf.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "relative_ekf_internal.hpp"

namespace flexstereo::filter {

using namespace detail;

RelativeEkf::RelativeEkf(const BaselinePrior& prior, const RelativeEkfOptions& options)
    : prior_(prior), opt_(options) {
  opt_.validate();
  try {
    prior_.validate("RelativeEkf prior");
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  {
    // The prior update holds h(delta) (second-order terms subtracted), whose covariance this is.
    const Eigen::SelfAdjointEigenSolver<Mat6> es(prior_.conditional_covariance());
    prior_axes_ = es.eigenvectors();
    prior_lambda_ = es.eigenvalues();
    prior_match_.lambda = prior_match_.ms_u = prior_lambda_ * opt_.prior_covariance_scale;
  }
  noise_.accel_psd = opt_.accel_random_walk * opt_.accel_random_walk;
  noise_.omega_common_mode = opt_.omega_common_mode;
  if (opt_.omega_common_mode) {
    noise_.omega_psd = opt_.omega_common_random_walk * opt_.omega_common_random_walk;
    noise_.omega_rel_psd = opt_.omega_rel_random_walk.cwiseAbs2().asDiagonal();
  } else {
    noise_.omega_psd = opt_.omega_random_walk * opt_.omega_random_walk;
  }
  if (opt_.biases_estimated()) {  // the difference of two independent walks: twice one IMU's PSD
    noise_.gyro_bias_psd = 2.0 * opt_.gyro_bias_random_walk * opt_.gyro_bias_random_walk;
    noise_.accel_bias_psd = 2.0 * opt_.accel_bias_random_walk * opt_.accel_bias_random_walk;
  }
  dt_imu_s_[0] = dt_imu_s_[1] = 1.0 / opt_.imu_rate_hz;
  const size_t cap = static_cast<size_t>(std::ceil(opt_.history_s * opt_.imu_rate_hz * 2.0 * 1.25)) + 16;
  ring_.resize(needs_two_imus(opt_.mode) ? cap : 1);
  latest_ = prior_estimate(0);
  latest_.health.status = HealthStatus::kUninitialized;
}

// ---------------------------------------------------------------- public entry points

void RelativeEkf::add_imu(const ImuSample& s) {
  if (!check_imu(s)) return;
  if (opt_.mode == Mode::kFixed) {
    if (s.t_ns > latest_.t_ns) emit(prior_estimate(s.t_ns));
    return;
  }
  if (opt_.mode == Mode::kVisualPrior) {
    ++diag_.imu_ignored_mode;
    return;
  }
  auto it = imu_buffer_.end();
  while (it != imu_buffer_.begin() && std::prev(it)->t_ns > s.t_ns) --it;
  imu_buffer_.insert(it, s);
  process_ready(false);
}

void RelativeEkf::add_measurement(const RelativePoseMeasurement& m_in) {
  std::string why;
  if (!validate_measurement(m_in, why)) {
    ++diag_.meas_rejected_invalid;
    note(m_in.t_ns, "measurement rejected: " + why);
    return;
  }
  RelativePoseMeasurement m = m_in;
  m.T_i1_i2.q.normalize();
  switch (opt_.mode) {
    case Mode::kFixed:
      if (m.t_ns > latest_.t_ns) emit(prior_estimate(m.t_ns));
      return;
    case Mode::kImuPrior:
    case Mode::kImuOnly:
      ++diag_.meas_ignored_mode;
      return;
    case Mode::kVisualPrior: {
      if (!meas_history_.empty() && m.t_ns <= meas_history_.back().t_ns) {
        ++diag_.meas_rejected_too_old;
        note(m.t_ns, "measurement not newer than the previous one: rejected");
        return;
      }
      RelativePoseMeasurement out = m;
      if (m.from_vision) {
        ++diag_.vision_applied;
        last_vision_ns_ = m.t_ns;
        last_vision_ = m;
      } else if (last_vision_ && m.t_ns - last_vision_ns_ <= to_ns(opt_.visual_hold_s)) {
        // The wing 50 ms ago is a better estimate of the wing now than its mean over the day.
        out = *last_vision_;
        out.t_ns = m.t_ns;
        out.covariance += (m.t_ns - last_vision_ns_) / (opt_.visual_hold_s * kNsPerS) * m.covariance;
        out.from_vision = false;
        ++diag_.vision_held;
      } else {
        ++diag_.prior_applied;
      }
      meas_history_.push_back(out);
      while (meas_history_.front().t_ns < m.t_ns - to_ns(opt_.history_s)) meas_history_.pop_front();
      emit(measurement_estimate(out));
      return;
    }
    case Mode::kFull:
      // The filter runs its own prior pseudo-measurement at prior_rate_hz; a substituted prior from
      // the vision stage would count the prior twice.
      // A solution the prior's gate rejected still counts here: the filter's prediction gates it.
      if (!m.from_vision && !m.raw_vision_valid) {
        ++diag_.meas_ignored_mode;
        return;
      }
      break;
  }
  const int64_t newest_any = std::max(newest_[0], newest_[1]);
  if (newest_any != INT64_MIN && m.t_ns > newest_any + to_ns(opt_.max_time_jump_s)) {
    ++diag_.meas_rejected_time_jump;
    note(m.t_ns, "measurement stamp far ahead of the IMU streams: rejected");
    return;
  }
  if (!initialized_ || m.t_ns > t_ns_) {
    auto it = pending_meas_.end();
    while (it != pending_meas_.begin() && std::prev(it)->t_ns > m.t_ns) --it;
    pending_meas_.insert(it, m);
    if (static_cast<int>(pending_meas_.size()) > opt_.max_pending_measurements) {
      pending_meas_.pop_front();
      ++diag_.meas_dropped_overflow;
      note(m.t_ns, "pending measurement queue full: oldest dropped");
    }
    return;
  }
  apply_measurement_at(m);
  latest_ = make_estimate(t_ns_, x_, P_);
}

void RelativeEkf::flush() {
  if (needs_two_imus(opt_.mode)) process_ready(true);
}

// ---------------------------------------------------------------- processing

void RelativeEkf::process_ready(bool flush_all) {
  const int64_t timeout = to_ns(opt_.merge_timeout_s);
  while (!imu_buffer_.empty()) {
    const ImuSample s = imu_buffer_.front();
    const int64_t newest_any = std::max(newest_[0], newest_[1]);
    const bool both_passed = newest_[0] >= s.t_ns && newest_[1] >= s.t_ns;
    const bool timed_out = newest_any - s.t_ns >= timeout;
    if (!(flush_all || both_passed || timed_out)) break;
    imu_buffer_.pop_front();
    const bool emit_now = imu_buffer_.empty() || imu_buffer_.front().t_ns != s.t_ns;
    process_sample(s, emit_now);
  }
}

void RelativeEkf::initialize(int64_t t_ns, const ImuSample* s1, const ImuSample* s2) {
  // The biases belong to the sensors, not to the wing: a reset keeps their estimate and variance.
  const Vec3 b_gyro = initialized_ ? x_.b_gyro : Vec3::Zero(), b_accel = initialized_ ? x_.b_accel : Vec3::Zero();
  const Mat3 P_bg = P_.block<3, 3>(kBiasGyro, kBiasGyro), P_ba = P_.block<3, 3>(kBiasAccel, kBiasAccel);
  const bool keep_bias = initialized_ && opt_.biases_estimated();
  x_ = EkfState{};
  if (keep_bias) { x_.b_gyro = b_gyro; x_.b_accel = b_accel; }
  x_.q_i1_i2 = prior_.T_mu.q;
  x_.p_i1_i2 = prior_.T_mu.p;
  const Mat3 C = x_.q_i1_i2.toRotationMatrix();
  const double big = 10.0;  // sigma for a state with no sample to start from [rad/s, m/s^2]
  if (s1) { x_.omega_i1 = s1->omega; x_.a_i1 = s1->specific_force; }
  if (s2) { x_.omega_i2 = s2->omega; x_.a_i2 = s2->specific_force; }
  // A missing IMU starts from the other one through the prior rotation (rigid-wing guess).
  if (s1 && !s2) { x_.omega_i2 = C.transpose() * x_.omega_i1; x_.a_i2 = C.transpose() * x_.a_i1; }
  if (s2 && !s1) { x_.omega_i1 = C * x_.omega_i2; x_.a_i1 = C * x_.a_i2; }
  P_.setZero();
  const Vec6 var = prior_.sigma.cwiseAbs2();
  P_.block<3, 3>(kTheta, kTheta).diagonal() = var.head<3>();
  P_.block<3, 3>(kPos, kPos).diagonal() = var.tail<3>();
  const double so1 = s1 ? opt_.init_sigma_omega : big, so2 = s2 ? opt_.init_sigma_omega : big;
  const double sa1 = s1 ? opt_.init_sigma_accel : big, sa2 = s2 ? opt_.init_sigma_accel : big;
  P_.block<3, 3>(kOmega1, kOmega1).diagonal().setConstant(so1 * so1);
  P_.block<3, 3>(kOmega2, kOmega2).diagonal().setConstant(so2 * so2);
  P_.block<3, 3>(kVel, kVel).diagonal().setConstant(opt_.init_sigma_velocity * opt_.init_sigma_velocity);
  P_.block<3, 3>(kAcc1, kAcc1).diagonal().setConstant(sa1 * sa1);
  P_.block<3, 3>(kAcc2, kAcc2).diagonal().setConstant(sa2 * sa2);
  if (keep_bias) {
    P_.block<3, 3>(kBiasGyro, kBiasGyro) = P_bg;
    P_.block<3, 3>(kBiasAccel, kBiasAccel) = P_ba;
  } else if (opt_.biases_estimated()) {
    P_.block<3, 3>(kBiasGyro, kBiasGyro).diagonal().setConstant(opt_.init_sigma_gyro_bias * opt_.init_sigma_gyro_bias);
    P_.block<3, 3>(kBiasAccel, kBiasAccel).diagonal().setConstant(opt_.init_sigma_accel_bias * opt_.init_sigma_accel_bias);
  }
  prior_over_since_ns_ = -1;
  t_ns_ = t_ns;
  last_prior_ns_ = t_ns;
  last_sample_ns_[0] = last_sample_ns_[1] = t_ns;  // silence is judged from here on
  consecutive_nis_rejects_ = 0;
  ring_size_ = 0;
  applied_meas_.clear();
  initialized_ = true;
}

void RelativeEkf::propagate_to(int64_t t_ns) {
  if (t_ns <= t_ns_) return;
  const double dt = (t_ns - t_ns_) / kNsPerS;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / opt_.max_propagation_step_s)));
  for (int i = 0; i < n; ++i) propagate(x_, P_, dt / n, noise_);
  t_ns_ = t_ns;
}

bool RelativeEkf::bias_held(int64_t t_ns) const {
  return opt_.mode == Mode::kFull && opt_.biases_estimated() && opt_.bias_hold_without_vision_s > 0.0 &&
         t_ns - last_vision_ns_ > to_ns(opt_.bias_hold_without_vision_s);
}

void RelativeEkf::imu_update(const ImuSample& s, double r_gyro, double r_accel) {
  const int r = rig_index(s.rig);
  // IMU 1's biases are absorbed by omega_i1, a_i1; IMU 2's readings carry the relative biases.
  const bool hold = bias_held(s.t_ns);
  if (hold != bias_hold_active_ && !replaying_) {
    if (hold) ++diag_.bias_hold_events;
    note(s.t_ns, hold ? "no vision: relative IMU biases held until it returns" : "vision back: biases estimated again");
    bias_hold_active_ = hold;
  }
  const bool ok = update_imu(x_, P_, omega_offset(r), r == 0 ? kNoBias : kBiasGyro, s.omega, r_gyro, hold) &&
                  update_imu(x_, P_, accel_offset(r), r == 0 ? kNoBias : kBiasAccel, s.specific_force, r_accel, hold);
  if (!ok && !replaying_) {
    ++diag_.meas_numerical_failures;
    note(s.t_ns, "IMU update skipped: innovation covariance not positive definite");
  }
}

void RelativeEkf::process_sample(const ImuSample& s, bool emit_now) {
  const int r = rig_index(s.rig);
  if (!initialized_) {
    const ImuSample* first[2] = {nullptr, nullptr};
    first[r] = &s;
    for (const auto& b : imu_buffer_) {
      const int rb = rig_index(b.rig);
      if (!first[rb]) first[rb] = &b;
    }
    initialize(s.t_ns, first[0], first[1]);
  } else if (s.t_ns - t_ns_ > to_ns(opt_.max_imu_gap_s)) {
    ++diag_.resets_gap;
    reset_to_prior(s.t_ns, "IMU gap longer than max_imu_gap_s");
  }
  // White noise of density n sampled every dt has variance n^2/dt: track the real interval (the
  // configured rate is only the starting guess), ignoring gaps and bursts.
  if (have_last_imu_[r]) {
    const double dt = (s.t_ns - last_imu_[r].t_ns) / kNsPerS;
    if (dt > 0.25 * dt_imu_s_[r] && dt < 4.0 * dt_imu_s_[r]) dt_imu_s_[r] += 0.1 * (dt - dt_imu_s_[r]);
  }
  // A driver's own per-sample covariance, when it sends one, replaces the configured density.
  const double r_gyro = s.omega_variance > 0.0 ? s.omega_variance
                                               : opt_.gyro_noise_density * opt_.gyro_noise_density / dt_imu_s_[r];
  const double r_accel = s.specific_force_variance > 0.0
                             ? s.specific_force_variance
                             : opt_.accel_noise_density * opt_.accel_noise_density / dt_imu_s_[r];
  propagate_to(s.t_ns);
  imu_update(s, r_gyro, r_accel);
  ++diag_.imu_processed;
  last_imu_[r] = s;
  have_last_imu_[r] = true;
  last_sample_ns_[r] = s.t_ns;
  silent_[r] = false;
  const int64_t silent_ns = to_ns(opt_.imu_silent_timeout_s);
  for (int k = 0; k < 2; ++k) {
    if (!silent_[k] && s.t_ns - last_sample_ns_[k] > silent_ns) {
      silent_[k] = true;
      ++(k == 0 ? diag_.imu1_silent_events : diag_.imu2_silent_events);
      note(s.t_ns, k == 0 ? "imu1 silent" : "imu2 silent");
    }
  }
  // Both IMU modes: vision carries no scale, so the prior keeps |p| (and z) bounded in full mode too.
  double prior_scale = 0.0;  // R = Sigma_c * covariance_scale * prior_scale; 0 = no prior update now
  if (prior_mode(opt_.mode)) {
    const double since_s = (s.t_ns - last_prior_ns_) / kNsPerS;
    if (opt_.prior_every_sample) {
      // The information of one Sigma_c measurement per 1/rate_hz, spread over every IMU stamp: the
      // state never drifts a whole prior period (lever-arm gyro noise moves p by ~sigma_x in 50 ms).
      if (since_s > 0.0) prior_scale = std::max(1.0, 1.0 / (opt_.prior_rate_hz * since_s));
    } else if (since_s * opt_.prior_rate_hz >= 1.0 - 1e-9) {
      prior_scale = 1.0;
    }
  }
  if (prior_scale > 0.0) apply_prior(s.t_ns, prior_scale);
  check_divergence(s.t_ns);
  ring_push(Snapshot{s.t_ns, s, reset_pending_output_ ? 0.0 : prior_scale, r_gyro, r_accel, x_, P_, prior_match_});
  apply_pending();
  if (emit_now) emit(make_estimate(t_ns_, x_, P_));
}

// ---------------------------------------------------------------- output

Estimate RelativeEkf::make_estimate(int64_t t_ns, const EkfState& x, const ErrMat& P) const {
  Estimate e;
  e.t_ns = t_ns;
  e.T_i1_i2 = Pose(x.q_i1_i2, x.p_i1_i2);
  e.covariance.block<3, 3>(0, 0) = P.block<3, 3>(kTheta, kTheta);
  e.covariance.block<3, 3>(0, 3) = P.block<3, 3>(kTheta, kPos);
  e.covariance.block<3, 3>(3, 0) = P.block<3, 3>(kPos, kTheta);
  e.covariance.block<3, 3>(3, 3) = P.block<3, 3>(kPos, kPos);
  e.v_i1 = x.v_i1;
  e.omega_i1 = x.omega_i1;
  e.omega_i2 = x.omega_i2;
  e.b_gyro = x.b_gyro;
  e.b_accel = x.b_accel;
  const int64_t window = to_ns(opt_.source_window_s);
  e.sources = prior_mode(opt_.mode) ? kSourcePrior : 0;
  if (t_ns - last_sample_ns_[0] <= window) e.sources |= kSourceImu1;
  if (t_ns - last_sample_ns_[1] <= window) e.sources |= kSourceImu2;
  if (opt_.mode == Mode::kFull && t_ns - last_vision_ns_ <= window) e.sources |= kSourceVision;
  Health& h = e.health;
  h.nis = last_nis_;
  h.nis_prior = last_prior_nis_;
  h.prior_scale = prior_match_.lambda.cwiseQuotient(prior_lambda_ * opt_.prior_covariance_scale).maxCoeff();
  h.max_sigma_rot_rad = std::sqrt(e.covariance.diagonal().head<3>().maxCoeff());
  h.max_sigma_pos_m = std::sqrt(e.covariance.diagonal().tail<3>().maxCoeff());
  h.rejected_imu = diag_.imu_rejected();
  h.rejected_measurements = diag_.meas_rejected();
  h.resets = diag_.resets();
  if (!initialized_) h.status = HealthStatus::kUninitialized;
  else if (reset_pending_output_) h.status = HealthStatus::kReset;
  else if (silent_[0] || silent_[1] || h.max_sigma_rot_rad > opt_.degraded_sigma_rot_rad ||
           h.max_sigma_pos_m > opt_.degraded_sigma_pos_m ||
           consecutive_nis_rejects_ >= opt_.degraded_consecutive_rejects)
    h.status = HealthStatus::kDegraded;
  else h.status = HealthStatus::kOk;
  return e;
}

Estimate RelativeEkf::prior_estimate(int64_t t_ns) const {
  Estimate e;
  e.t_ns = t_ns;
  e.T_i1_i2 = prior_.T_mu;
  e.covariance = prior_.covariance();
  e.sources = kSourcePrior;
  e.health.status = reset_pending_output_ ? HealthStatus::kReset : HealthStatus::kOk;
  e.health.resets = diag_.resets();
  e.health.max_sigma_rot_rad = prior_.sigma.head<3>().maxCoeff();
  e.health.max_sigma_pos_m = prior_.sigma.tail<3>().maxCoeff();
  e.health.rejected_imu = diag_.imu_rejected();
  e.health.rejected_measurements = diag_.meas_rejected();
  return e;
}

Estimate RelativeEkf::measurement_estimate(const RelativePoseMeasurement& m) const {
  Estimate e = prior_estimate(m.t_ns);
  e.T_i1_i2 = m.T_i1_i2;
  e.covariance = m.covariance;
  e.sources = kSourcePrior | (m.from_vision ? kSourceVision : 0);
  e.health.max_sigma_rot_rad = std::sqrt(m.covariance.diagonal().head<3>().maxCoeff());
  e.health.max_sigma_pos_m = std::sqrt(m.covariance.diagonal().tail<3>().maxCoeff());
  return e;
}

void RelativeEkf::emit(const Estimate& e) {
  latest_ = e;
  reset_pending_output_ = false;
  if (output_) output_(e);
}

std::optional<Estimate> RelativeEkf::estimate_at(int64_t t_ns) const {
  switch (opt_.mode) {
    case Mode::kFixed: return prior_estimate(t_ns);
    case Mode::kVisualPrior: {  // held, not interpolated: the latest measurement at or before t
      const StampBracket b = bracket_stamp(meas_history_.size(), t_ns, kNoGapLimit,
                                           [this](size_t i) { return meas_history_[i].t_ns; });
      if (b.status == StampLookup::kEmpty || b.status == StampLookup::kTooOld) return std::nullopt;
      Estimate e = measurement_estimate(meas_history_[b.before]);
      e.t_ns = t_ns;
      return e;
    }
    default: break;
  }
  const StampBracket b = ring_bracket(t_ns);
  if (b.exact()) return make_estimate(t_ns, ring_at(b.before).x, ring_at(b.before).P);
  if (!b.ok()) return std::nullopt;
  const Snapshot& a = ring_at(b.before);
  const Snapshot& c = ring_at(b.after);
  EkfState xi = a.x;
  const Pose Ti = interpolate(Pose(a.x.q_i1_i2, a.x.p_i1_i2), Pose(c.x.q_i1_i2, c.x.p_i1_i2), b.s);
  xi.q_i1_i2 = Ti.q;
  xi.p_i1_i2 = Ti.p;
  return make_estimate(t_ns, xi, interpolated_covariance(a.P, c.P));
}

}  // namespace flexstereo::filter

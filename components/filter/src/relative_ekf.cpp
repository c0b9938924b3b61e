#include "flexstereo/filter/relative_ekf.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexstereo::filter {
namespace {

constexpr double kNsPerS = 1e9;
int64_t to_ns(double s) { return static_cast<int64_t>(std::llround(s * kNsPerS)); }
int rig_index(RigId r) { return r == RigId::kRig1 ? 0 : 1; }
int omega_offset(int rig) { return rig == 0 ? kOmega1 : kOmega2; }
int accel_offset(int rig) { return rig == 0 ? kAcc1 : kAcc2; }
bool imu_mode(Mode m) { return m == Mode::kImuPrior || m == Mode::kFull || m == Mode::kImuOnly; }
bool prior_mode(Mode m) { return m == Mode::kImuPrior || m == Mode::kFull; }

}  // namespace

const char* to_string(HealthStatus s) {
  switch (s) {
    case HealthStatus::kOk: return "ok";
    case HealthStatus::kDegraded: return "degraded";
    case HealthStatus::kReset: return "reset";
    case HealthStatus::kUninitialized: return "uninitialized";
  }
  return "unknown";
}

uint64_t Diagnostics::imu_rejected() const {
  return imu_rejected_nonfinite + imu_rejected_saturated + imu_rejected_duplicate + imu_rejected_out_of_order +
         imu_rejected_late + imu_rejected_time_jump;
}
uint64_t Diagnostics::meas_rejected() const {
  return vision_rejected_nis + meas_rejected_invalid + meas_rejected_too_old + meas_rejected_time_jump +
         meas_dropped_overflow + meas_numerical_failures;
}

RelativeEkf::RelativeEkf(const BaselinePrior& prior, const RelativeEkfOptions& options)
    : prior_(prior), opt_(options) {
  opt_.validate();
  try {
    prior_.validate("RelativeEkf prior");
  } catch (const std::exception& e) {
    throw std::invalid_argument(e.what());
  }
  {
    const Eigen::SelfAdjointEigenSolver<Mat6> es(prior_.covariance());
    prior_axes_ = es.eigenvectors();
    prior_lambda_ = es.eigenvalues();
  }
  noise_.omega_psd = opt_.omega_random_walk * opt_.omega_random_walk;
  noise_.accel_psd = opt_.accel_random_walk * opt_.accel_random_walk;
  if (opt_.biases_estimated()) {  // the difference of two independent walks: twice one IMU's PSD
    noise_.gyro_bias_psd = 2.0 * opt_.gyro_bias_random_walk * opt_.gyro_bias_random_walk;
    noise_.accel_bias_psd = 2.0 * opt_.accel_bias_random_walk * opt_.accel_bias_random_walk;
  }
  dt_imu_s_[0] = dt_imu_s_[1] = 1.0 / opt_.imu_rate_hz;
  const size_t cap = static_cast<size_t>(std::ceil(opt_.history_s * opt_.imu_rate_hz * 2.0 * 1.25)) + 16;
  ring_.resize(imu_mode(opt_.mode) ? cap : 1);
  latest_ = prior_estimate(0);
  latest_.health.status = HealthStatus::kUninitialized;
}

void RelativeEkf::note(int64_t t_ns, const std::string& msg) {
  diag_.last_message = msg;
  diag_.last_message_t_ns = t_ns;
}

// ---------------------------------------------------------------- input gating

bool RelativeEkf::check_imu(const ImuSample& s) {
  if (s.rig != RigId::kRig1 && s.rig != RigId::kRig2) {
    ++diag_.imu_rejected_nonfinite;
    note(s.t_ns, "IMU sample with invalid rig id");
    return false;
  }
  const int r = rig_index(s.rig);
  const char* name = r == 0 ? "imu1" : "imu2";
  if (!s.omega.allFinite() || !s.specific_force.allFinite()) {
    ++diag_.imu_rejected_nonfinite;
    note(s.t_ns, std::string(name) + ": NaN/Inf sample rejected");
    return false;
  }
  if (!(std::isfinite(s.omega_variance) && s.omega_variance >= 0.0 && std::isfinite(s.specific_force_variance) &&
        s.specific_force_variance >= 0.0)) {
    ++diag_.imu_rejected_nonfinite;
    note(s.t_ns, std::string(name) + ": sample with a negative or non-finite covariance rejected");
    return false;
  }
  if (s.omega.cwiseAbs().maxCoeff() > opt_.max_angular_rate ||
      s.specific_force.cwiseAbs().maxCoeff() > opt_.max_specific_force) {
    ++diag_.imu_rejected_saturated;
    note(s.t_ns, std::string(name) + ": saturated/absurd sample rejected");
    return false;
  }
  if (newest_[r] != INT64_MIN && s.t_ns <= newest_[r]) {
    if (s.t_ns == newest_[r]) {
      ++diag_.imu_rejected_duplicate;
      note(s.t_ns, std::string(name) + ": duplicate stamp rejected");
    } else {
      ++diag_.imu_rejected_out_of_order;
      note(s.t_ns, std::string(name) + ": out-of-order sample rejected");
    }
    return false;
  }
  if (initialized_ && s.t_ns <= t_ns_) {
    ++diag_.imu_rejected_late;
    note(s.t_ns, std::string(name) + ": sample older than the filter time rejected (arrived too late)");
    return false;
  }
  const int64_t newest_any = std::max(newest_[0], newest_[1]);
  if (newest_any != INT64_MIN && s.t_ns > newest_any + to_ns(opt_.max_time_jump_s)) {
    // A single stamp far ahead is corrupt; a consistent run of them means the clock really jumped.
    const bool follows = jump_count_ > 0 && s.t_ns >= jump_candidate_ns_ &&
                         s.t_ns - jump_candidate_ns_ < to_ns(opt_.max_time_jump_s);
    jump_count_ = follows ? jump_count_ + 1 : 1;
    jump_candidate_ns_ = s.t_ns;
    if (jump_count_ < opt_.resync_samples) {
      ++diag_.imu_rejected_time_jump;
      note(s.t_ns, std::string(name) + ": timestamp jumped forward, sample rejected");
      return false;
    }
    ++diag_.imu_resyncs;
    ++diag_.resets_resync;
    note(s.t_ns, "IMU clock jumped: re-synchronised, filter reset to the prior");
    imu_buffer_.clear();
    pending_meas_.clear();
    applied_meas_.clear();
    ring_size_ = 0;
    newest_[0] = newest_[1] = INT64_MIN;
    initialized_ = false;
    reset_pending_output_ = true;
    jump_count_ = 0;
  } else {
    jump_count_ = 0;
  }
  newest_[r] = s.t_ns;
  ++diag_.imu_accepted;
  return true;
}

namespace {
bool valid_pose_covariance(const Pose& T, const Mat6& C, std::string& why) {
  if (!T.p.allFinite() || !T.q.coeffs().allFinite()) return why = "non-finite pose", false;
  if (std::abs(T.q.norm() - 1.0) > 1e-3) return why = "quaternion not unit", false;
  if (T.p.norm() < 1e-6) return why = "zero translation (no direction)", false;
  if (!C.allFinite()) return why = "non-finite covariance", false;
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + C.cwiseAbs().maxCoeff()))
    return why = "covariance not symmetric", false;
  Eigen::LLT<Mat6> llt(C);
  if (llt.info() != Eigen::Success) return why = "covariance not positive definite", false;
  return true;
}
}  // namespace

bool RelativeEkf::validate_measurement(const RelativePoseMeasurement& m, std::string& why) const {
  if (!valid_pose_covariance(m.T_i1_i2, m.covariance, why)) return false;
  if (opt_.mode == Mode::kFull && (m.from_vision || m.raw_vision_valid) &&
      !valid_pose_covariance(m.T_i1_i2_vision, m.covariance_vision, why)) {
    why = "unfused vision solution: " + why;
    return false;
  }
  return true;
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
      meas_history_.push_back(m);
      while (meas_history_.front().t_ns < m.t_ns - to_ns(opt_.history_s)) meas_history_.pop_front();
      if (m.from_vision) { ++diag_.vision_applied; last_vision_ns_ = m.t_ns; } else { ++diag_.prior_applied; }
      emit(measurement_estimate(m));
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
  if (imu_mode(opt_.mode)) process_ready(true);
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

void RelativeEkf::reset_to_prior(int64_t t_ns, const std::string& why) {
  note(t_ns, "filter reset to the prior: " + why);
  reset_pending_output_ = true;
  initialize(t_ns, have_last_imu_[0] ? &last_imu_[0] : nullptr, have_last_imu_[1] ? &last_imu_[1] : nullptr);
}

void RelativeEkf::propagate_to(int64_t t_ns) {
  if (t_ns <= t_ns_) return;
  const double dt = (t_ns - t_ns_) / kNsPerS;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / opt_.max_propagation_step_s)));
  for (int i = 0; i < n; ++i) propagate(x_, P_, dt / n, noise_);
  t_ns_ = t_ns;
}

void RelativeEkf::imu_update(const ImuSample& s, double r_gyro, double r_accel) {
  const int r = rig_index(s.rig);
  // IMU 1's biases are absorbed by omega_i1, a_i1; IMU 2's readings carry the relative biases.
  const bool ok = update_imu(x_, P_, omega_offset(r), r == 0 ? kNoBias : kBiasGyro, s.omega, r_gyro) &&
                  update_imu(x_, P_, accel_offset(r), r == 0 ? kNoBias : kBiasAccel, s.specific_force, r_accel);
  if (!ok && !replaying_) {
    ++diag_.meas_numerical_failures;
    note(s.t_ns, "IMU update skipped: innovation covariance not positive definite");
  }
}

bool RelativeEkf::apply_prior(int64_t t_ns, double r_scale) {
  Eigen::Matrix<double, 6, 1> r;
  Eigen::Matrix<double, 6, kErrorDim> H;
  Eigen::Matrix<double, 6, 6> R;
  pose_residual(x_, prior_.T_mu, prior_.covariance() * (opt_.prior_covariance_scale * r_scale), r, H, R);
  // The prior describes where the wing usually is, not a measurement of where it is now: during a
  // gust the state is legitimately many sigma away along the wing's main flex direction (roll with
  // z), so a large innovation is down-weighted (Huber) per principal direction of Sigma_c. The other
  // directions (the tip's geometry: z follows roll) keep their full weight.
  const Mat6 P_pose = pose_block(P_);
  const Eigen::LLT<Mat6> llt0(P_pose + R);
  const double nis0 = llt0.info() == Eigen::Success ? r.dot(llt0.solve(r)) : -1.0;
  bool downweighted = false;
  if (opt_.prior_robust_nis > 0.0 && nis0 > 0.0) {
    // Judged as one Sigma_c measurement (r_scale = 1), so spreading the prior over every sample
    // does not hide a disagreement behind the larger per-sample R.
    const Mat6& U = prior_axes_;  // eigenvectors of Sigma_c (R is a multiple of it)
    const Vec6 lambda1 = prior_lambda_ * opt_.prior_covariance_scale;
    Vec6 lambda = lambda1 * r_scale;
    const Mat6 P_u = U.transpose() * P_pose * U;
    const Vec6 r_u = U.transpose() * r;
    for (int k = 0; k < 6; ++k) {
      const double nis_k = r_u(k) * r_u(k) / (P_u(k, k) + lambda1(k));
      if (nis_k > opt_.prior_robust_nis) {
        lambda(k) *= nis_k / opt_.prior_robust_nis;
        downweighted = true;
      }
    }
    if (downweighted) R = U * lambda.asDiagonal() * U.transpose();
  }
  const double nis = update_pose(x_, P_, r, R) >= 0.0 ? nis0 : -1.0;
  last_prior_ns_ = t_ns;
  if (replaying_) return nis >= 0.0;
  ++diag_.prior_applied;
  if (nis < 0.0) {
    ++diag_.meas_numerical_failures;
    note(t_ns, "prior update failed numerically");
    return false;
  }
  last_prior_nis_ = nis;
  if (downweighted) ++diag_.prior_downweighted;
  // Only a sustained disagreement is divergence: a gust flexes the wing outside the calm-day model
  // for a fraction of a second, and the IMUs follow it.
  if (nis <= opt_.divergence_prior_nis) {
    prior_over_since_ns_ = -1;
  } else if (prior_over_since_ns_ < 0) {
    prior_over_since_ns_ = t_ns;
  } else if (t_ns - prior_over_since_ns_ > to_ns(opt_.divergence_prior_hold_s)) {
    ++diag_.resets_divergence;
    std::ostringstream os;
    os << "prior NIS " << nis << " > " << opt_.divergence_prior_nis << " for more than "
       << opt_.divergence_prior_hold_s << " s";
    reset_to_prior(t_ns, os.str());
  }
  return true;
}

bool RelativeEkf::apply_vision(const RelativePoseMeasurement& m) {
  Eigen::Matrix<double, 5, 1> r;
  Eigen::Matrix<double, 5, kErrorDim> H;
  Eigen::Matrix<double, 5, 5> R;
  // Full mode applies the prior itself (prior_rate_hz), so it takes the unfused vision solution; the
  // MAP-fused pose already holds the prior and would count it twice (over-confident z, p. docs/filter.md).
  const bool raw = opt_.mode == Mode::kFull && (m.from_vision || m.raw_vision_valid);
  rotation_direction_residual(x_, raw ? m.T_i1_i2_vision : m.T_i1_i2, raw ? m.covariance_vision : m.covariance, r, H,
                              R);
  // Rotation-only variant: the top 3 rows of the same residual (see RelativeEkfOptions).
  const bool use_dir = opt_.vision_use_direction || opt_.mode != Mode::kFull;
  const double gate = use_dir ? opt_.vision_nis_gate : opt_.vision_rotation_nis_gate;
  const double nis = use_dir ? update_joseph<5>(x_, P_, r, H, R, gate)
                             : update_joseph<3>(x_, P_, Eigen::Matrix<double, 3, 1>(r.head<3>()),
                                                Eigen::Matrix<double, 3, kErrorDim>(H.topRows<3>()),
                                                Eigen::Matrix3d(R.topLeftCorner<3, 3>()), gate);
  if (nis < 0.0) {
    if (!replaying_) { ++diag_.meas_numerical_failures; note(m.t_ns, "measurement update failed numerically"); }
    return false;
  }
  const bool rejected = nis > gate;
  if (replaying_) return !rejected;
  last_nis_ = nis;
  if (rejected) {
    ++diag_.vision_rejected_nis;
    ++consecutive_nis_rejects_;
    std::ostringstream os;
    os << "vision measurement rejected: NIS " << nis << " > " << gate;
    note(m.t_ns, os.str());
    return false;
  }
  consecutive_nis_rejects_ = 0;
  ++diag_.vision_applied;
  last_vision_ns_ = std::max(last_vision_ns_, m.t_ns);
  return true;
}

bool RelativeEkf::apply_measurement_at(const RelativePoseMeasurement& m) {
  // Latest snapshot at or before the stamp.
  size_t i = ring_size_;
  for (size_t k = ring_size_; k-- > 0;) {
    if (ring_at(k).t_ns <= m.t_ns) { i = k; break; }
  }
  if (i == ring_size_) {
    ++diag_.meas_rejected_too_old;
    note(m.t_ns, "measurement older than the state history: rejected");
    return false;
  }
  const EkfState x_now = x_;
  const ErrMat P_now = P_;
  const int64_t t_now = t_ns_;
  const Snapshot& base = ring_at(i);
  x_ = base.x;
  P_ = base.P;
  t_ns_ = base.t_ns;
  // Measurements applied earlier with stamps in (base, m] are not in the snapshot: re-apply first.
  replaying_ = true;
  for (const auto& e : applied_meas_) {
    if (e.t_ns <= base.t_ns) continue;
    if (e.t_ns > m.t_ns) break;
    propagate_to(e.t_ns);
    apply_vision(e);
  }
  replaying_ = false;
  propagate_to(m.t_ns);
  if (!apply_vision(m)) {
    x_ = x_now;
    P_ = P_now;
    t_ns_ = t_now;
    if (consecutive_nis_rejects_ >= opt_.max_consecutive_nis_rejects && opt_.max_consecutive_nis_rejects > 0) {
      ++diag_.resets_divergence;
      reset_to_prior(t_ns_, "too many consecutive vision NIS rejections");
    }
    return false;
  }
  // Keep it for later replays, in stamp order.
  auto it = applied_meas_.end();
  while (it != applied_meas_.begin() && std::prev(it)->t_ns > m.t_ns) --it;
  applied_meas_.insert(it, m);
  if (m.t_ns == base.t_ns) {  // the snapshot at the stamp now includes the measurement
    ring_at(i).x = x_;
    ring_at(i).P = P_;
  }
  if (i + 1 < ring_size_) {
    ++diag_.replays;
    replay_from(i + 1);
  }
  t_ns_ = std::max(t_ns_, t_now);
  return true;
}

void RelativeEkf::replay_from(size_t i) {
  // Re-run the stored samples (and the measurements applied between them) after a late update.
  replaying_ = true;
  int64_t t_applied = t_ns_;  // measurements up to here are already in the state
  for (size_t k = i; k < ring_size_; ++k) {
    Snapshot& s = ring_at(k);
    for (const auto& m : applied_meas_) {
      if (m.t_ns <= t_applied) continue;
      if (m.t_ns > s.t_ns) break;
      if (m.t_ns == s.t_ns) break;  // measurements at a sample's stamp follow the sample
      propagate_to(m.t_ns);
      apply_vision(m);
    }
    propagate_to(s.t_ns);
    imu_update(s.sample, s.r_gyro, s.r_accel);
    if (s.prior_r_scale > 0.0) apply_prior(s.t_ns, s.prior_r_scale);
    for (const auto& m : applied_meas_) {
      if (m.t_ns == s.t_ns && m.t_ns > t_applied) apply_vision(m);
    }
    t_applied = s.t_ns;
    s.x = x_;
    s.P = P_;
    ++diag_.replay_steps;
  }
  replaying_ = false;
}

void RelativeEkf::apply_pending() {
  while (!pending_meas_.empty() && pending_meas_.front().t_ns <= t_ns_) {
    const RelativePoseMeasurement m = pending_meas_.front();
    pending_meas_.pop_front();
    apply_measurement_at(m);
  }
}

void RelativeEkf::ring_push(const Snapshot& s) {
  if (ring_size_ < ring_.size()) {
    ring_at(ring_size_) = s;
    ++ring_size_;
  } else {
    ring_[ring_head_] = s;
    ring_head_ = (ring_head_ + 1) % ring_.size();
  }
  const int64_t oldest = ring_at(0).t_ns;
  while (!applied_meas_.empty() && applied_meas_.front().t_ns < oldest) applied_meas_.pop_front();
}

void RelativeEkf::check_divergence(int64_t t_ns) {
  const double max_rot = std::sqrt(P_.block<3, 3>(kTheta, kTheta).diagonal().maxCoeff());
  const double max_pos = std::sqrt(P_.block<3, 3>(kPos, kPos).diagonal().maxCoeff());
  std::string why;
  if (!x_.all_finite() || !P_.allFinite()) why = "non-finite state";
  else if (P_.diagonal().minCoeff() < 0.0) why = "negative variance";
  else if (opt_.mode == Mode::kImuOnly) return;  // nothing bounds it: its divergence is what it shows
  else if (max_rot > opt_.max_sigma_rot_rad) why = "rotation sigma above bound";
  else if (max_pos > opt_.max_sigma_pos_m) why = "position sigma above bound";
  if (why.empty()) return;
  ++diag_.resets_divergence;
  reset_to_prior(t_ns, why);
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
  ring_push(Snapshot{s.t_ns, s, reset_pending_output_ ? 0.0 : prior_scale, r_gyro, r_accel, x_, P_});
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
  h.max_sigma_rot_rad = std::sqrt(e.covariance.diagonal().head<3>().maxCoeff());
  h.max_sigma_pos_m = std::sqrt(e.covariance.diagonal().tail<3>().maxCoeff());
  h.rejected_imu = diag_.imu_rejected();
  h.rejected_measurements = diag_.meas_rejected();
  h.resets = diag_.resets();
  if (!initialized_) h.status = HealthStatus::kUninitialized;
  else if (reset_pending_output_) h.status = HealthStatus::kReset;
  else if (silent_[0] || silent_[1] || h.max_sigma_rot_rad > opt_.degraded_sigma_rot_rad ||
           h.max_sigma_pos_m > opt_.degraded_sigma_pos_m || consecutive_nis_rejects_ > 0)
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
  e.health.status = HealthStatus::kOk;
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
    case Mode::kVisualPrior: {
      for (auto it = meas_history_.rbegin(); it != meas_history_.rend(); ++it) {
        if (it->t_ns <= t_ns) {
          Estimate e = measurement_estimate(*it);
          e.t_ns = t_ns;
          return e;
        }
      }
      return std::nullopt;
    }
    default: break;
  }
  if (ring_size_ == 0 || t_ns < ring_at(0).t_ns || t_ns > ring_at(ring_size_ - 1).t_ns) return std::nullopt;
  size_t lo = 0, hi = ring_size_ - 1;  // binary search: ring_at(lo).t <= t < ring_at(hi).t
  if (ring_at(hi).t_ns == t_ns) return make_estimate(t_ns, ring_at(hi).x, ring_at(hi).P);
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (ring_at(mid).t_ns <= t_ns ? lo : hi) = mid;
  }
  const Snapshot& a = ring_at(lo);
  const Snapshot& b = ring_at(hi);
  const double s = b.t_ns > a.t_ns ? double(t_ns - a.t_ns) / double(b.t_ns - a.t_ns) : 0.0;
  EkfState xi = a.x;
  const Pose Ti = interpolate(Pose(a.x.q_i1_i2, a.x.p_i1_i2), Pose(b.x.q_i1_i2, b.x.p_i1_i2), s);
  xi.q_i1_i2 = Ti.q;
  xi.p_i1_i2 = Ti.p;
  return make_estimate(t_ns, xi, a.P);
}

}  // namespace flexstereo::filter

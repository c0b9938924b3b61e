// RelativeEkf input gating: every IMU sample and measurement is checked before it can touch the state.
#include "flexstereo/filter/relative_ekf.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <sstream>

#include "relative_ekf_internal.hpp"

namespace flexstereo::filter {

using namespace detail;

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

}  // namespace flexstereo::filter

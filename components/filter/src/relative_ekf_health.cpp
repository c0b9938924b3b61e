// RelativeEkf health: diagnostics counters, divergence checks and resets to the prior.
#include "flexstereo/filter/relative_ekf.hpp"

#include <sstream>

#include "relative_ekf_internal.hpp"

namespace flexstereo::filter {

using namespace detail;

uint64_t Diagnostics::imu_rejected() const {
  return imu_rejected_nonfinite + imu_rejected_saturated + imu_rejected_duplicate + imu_rejected_out_of_order +
         imu_rejected_late + imu_rejected_time_jump;
}
uint64_t Diagnostics::meas_rejected() const {
  return vision_rejected_nis + meas_rejected_invalid + meas_rejected_too_old + meas_rejected_time_jump +
         meas_dropped_overflow + meas_numerical_failures;
}

void RelativeEkf::note(int64_t t_ns, const std::string& msg) {
  diag_.last_message = msg;
  diag_.last_message_t_ns = t_ns;
}

void RelativeEkf::reset_to_prior(int64_t t_ns, const std::string& why) {
  note(t_ns, "filter reset to the prior: " + why);
  reset_pending_output_ = true;
  initialize(t_ns, have_last_imu_[0] ? &last_imu_[0] : nullptr, have_last_imu_[1] ? &last_imu_[1] : nullptr);
}

void RelativeEkf::reset(const std::string& why) {
  ++diag_.resets_requested;
  if (initialized_) {
    reset_to_prior(t_ns_, why);  // history and replays restart from here (initialize clears them)
  } else {
    note(latest_.t_ns, "filter reset to the prior: " + why);
    reset_pending_output_ = true;
  }
  last_vision_.reset();  // visual_prior: nothing held across the reset
  meas_history_.clear();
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

}  // namespace flexstereo::filter

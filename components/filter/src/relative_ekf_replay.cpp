// RelativeEkf out-of-sequence handling: the snapshot ring and the replay from a snapshot.
#include "flexstereo/filter/relative_ekf.hpp"

#include <algorithm>

#include "relative_ekf_internal.hpp"

namespace flexstereo::filter {

using namespace detail;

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
    s.prior_match = prior_match_;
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

}  // namespace flexstereo::filter

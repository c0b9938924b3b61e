// RelativeEkf measurement updates: the wing prior (robust, per principal direction), vision, and
// a measurement placed at its own stamp.
#include "flexstereo/filter/relative_ekf.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "flexstereo/common/attack_release.hpp"
#include "relative_ekf_internal.hpp"

namespace flexstereo::filter {

using namespace detail;

bool RelativeEkf::apply_prior(int64_t t_ns, double r_scale) {
  Eigen::Matrix<double, 6, 1> r;
  Eigen::Matrix<double, 6, 6> R;
  pose_residual(x_, prior_.T_mu, prior_.conditional_covariance() * (opt_.prior_covariance_scale * r_scale), r, R);
  // The wing model holds h(delta) of the state's deviation delta = -r: the deviation itself, with the
  // second-order terms subtracted on their axes. Pseudo-measurement h = 0: residual -h, Jacobian
  // G = dh/ddelta (the identity without terms).
  Mat6 G;
  r = -prior_.quadratic.residual(-r, &G);
  const Mat6 P_pose = G * pose_block(P_) * G.transpose();
  const Eigen::LLT<Mat6> llt0(P_pose + R);
  const double nis0 = llt0.info() == Eigen::Success ? r.dot(llt0.solve(r)) : -1.0;
  const Mat6& U = prior_axes_;  // eigenvectors of conditional_covariance() (R is a multiple of it)
  const Mat6 P_u = U.transpose() * P_pose * U;
  const Vec6 r_u = U.transpose() * r;
  const Vec6 lambda_c = prior_lambda_ * opt_.prior_covariance_scale;  // the calm-day model
  // Covariance matching: E[r_k^2] = P_kk + lambda_k for the wing's true spread lambda_k along
  // direction k. Averaged over adapt_time_s, the excess over P is the day's spread, never below the
  // calibrated one. Snapshots carry this average, so a replay redoes it exactly.
  PriorMatch& pm = prior_match_;
  if (opt_.prior_adapt_time_s > 0.0 && nis0 > 0.0) {
    const double dt = pm.t_ns < 0 ? 0.0 : (t_ns - pm.t_ns) / kNsPerS;
    const double attack_s = opt_.prior_adapt_attack_time_s > 0.0 ? opt_.prior_adapt_attack_time_s : opt_.prior_adapt_time_s;
    const Vec6 r2 = r_u.cwiseAbs2();
    for (int k = 0; k < 6; ++k) attack_release_step(pm.ms_u(k), r2(k), dt, attack_s, opt_.prior_adapt_time_s);
    pm.t_ns = t_ns;
    pm.lambda = (pm.ms_u - P_u.diagonal()).cwiseMax(lambda_c * opt_.prior_adapt_min_scale)
                    .cwiseMin(lambda_c * opt_.prior_adapt_max_scale);
  }
  const Vec6& lambda1 = opt_.prior_adapt_time_s > 0.0 ? pm.lambda : lambda_c;
  Vec6 lambda = lambda1 * r_scale;
  // The prior describes where the wing usually is, not a measurement of where it is now: during a
  // gust the state is legitimately many sigma away along the wing's main flex direction (roll with
  // z), so a large innovation is down-weighted (Huber) per principal direction of Sigma_c. The other
  // directions (the tip's geometry: z follows roll) keep their full weight.
  bool downweighted = false;
  if (opt_.prior_robust_nis > 0.0 && nis0 > 0.0) {
    // Judged as one Sigma_c measurement (r_scale = 1), so spreading the prior over every sample
    // does not hide a disagreement behind the larger per-sample R.
    for (int k = 0; k < 6; ++k) {
      const double nis_k = r_u(k) * r_u(k) / (P_u(k, k) + lambda1(k));
      if (nis_k > opt_.prior_robust_nis) {
        lambda(k) *= nis_k / opt_.prior_robust_nis;
        downweighted = true;
      }
    }
  }
  R = U * lambda.asDiagonal() * U.transpose();
  // The same linearised update as (residual r, H = G, noise R), written with H = I: G^-1 r with noise
  // G^-1 R G^-T, where G^-1 = 2 I - G (G is the identity but for the modelled rows, which read only
  // unmodelled axes).
  const Mat6 G_inv = 2.0 * Mat6::Identity() - G;
  const Mat6 R_pose = G_inv * R * G_inv.transpose();
  const double nis =
      update_pose(x_, P_, G_inv * r, 0.5 * (R_pose + R_pose.transpose()), bias_held(t_ns)) >= 0.0 ? nis0 : -1.0;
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
  Eigen::Matrix<double, 5, 6> H;
  Eigen::Matrix<double, 5, 5> R;
  // Full mode applies the prior itself (prior_rate_hz), so it takes the unfused vision solution; the
  // MAP-fused pose already holds the prior and would count it twice (over-confident z, p. docs/filter.md).
  const bool raw = opt_.mode == Mode::kFull && (m.from_vision || m.raw_vision_valid);
  rotation_direction_residual(x_, raw ? m.T_i1_i2_vision : m.T_i1_i2, raw ? m.covariance_vision : m.covariance, r, H,
                              R);
  // Rotation-only variant: the top 3 rows of the same residual (see RelativeEkfOptions).
  const bool use_dir = opt_.vision_use_direction || opt_.mode != Mode::kFull;
  const double gate = use_dir ? opt_.vision_nis_gate : opt_.vision_rotation_nis_gate;
  const double nis = use_dir ? update_theta_p<5>(x_, P_, r, H, R, gate)
                             : update_theta_p<3>(x_, P_, Eigen::Matrix<double, 3, 1>(r.head<3>()),
                                                 Eigen::Matrix<double, 3, 6>(H.topRows<3>()),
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
  // Latest snapshot at or before the stamp (the newest one for a stamp ahead of the history).
  const StampBracket b = ring_bracket(m.t_ns);
  if (b.status == StampLookup::kEmpty || b.status == StampLookup::kTooOld) {
    ++diag_.meas_rejected_too_old;
    note(m.t_ns, "measurement older than the state history: rejected");
    return false;
  }
  const EkfState x_now = x_;
  const ErrMat P_now = P_;
  const PriorMatch pm_now = prior_match_;
  const int64_t t_now = t_ns_;
  const size_t i = b.before;
  const Snapshot& base = ring_at(i);
  x_ = base.x;
  P_ = base.P;
  prior_match_ = base.prior_match;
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
    prior_match_ = pm_now;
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

}  // namespace flexstereo::filter

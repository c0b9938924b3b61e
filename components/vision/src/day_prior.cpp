#include "flexstereo/vision/day_prior.hpp"

#include <algorithm>
#include <cmath>

#include "flexstereo/common/attack_release.hpp"

namespace flexstereo::vision {

DayMatchedPrior::DayMatchedPrior(const Mat6& Sigma_c, const DayMatchOptions& options)
    : o_(options), Sigma_c_(0.5 * (Sigma_c + Sigma_c.transpose())) {}

void DayMatchedPrior::observe(int64_t t_ns, const Vec6& delta_v, const Mat6& Sigma_v) {
  if (o_.time_s <= 0.0 || !delta_v.allFinite() || !Sigma_v.allFinite()) return;
  const double dt = t_ns_ < 0 || t_ns <= t_ns_ ? 0.0 : (t_ns - t_ns_) * 1e-9;
  if (t_ns > t_ns_) t_ns_ = t_ns;
  // (delta_i^2 - s_ii) / Sigma_c,ii has variance 2 (alpha + s_ii / Sigma_c,ii)^2: weigh each axis by its
  // inverse, relative to an exact measurement. Only axes the solution resolves at least as well as the
  // day's prior count. The clip is in calm-day units, not alpha's: a clip that grew with alpha would let
  // vision's occasional wrong solutions (1-2 % of pairs) ratchet alpha up on a calm day.
  double sum_w = 0.0, sum_wa = 0.0, best_w = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double c = Sigma_c_(i, i);
    if (!(c > 0.0) || !(Sigma_v(i, i) >= 0.0) || Sigma_v(i, i) > alpha_ * c) continue;
    const double w = std::pow(alpha_ * c / (alpha_ * c + Sigma_v(i, i)), 2);
    const double a_i = std::min((delta_v(i) * delta_v(i) - Sigma_v(i, i)) / c, o_.sample_clip);
    sum_w += w;
    sum_wa += w * a_i;
    best_w = std::max(best_w, w);
  }
  if (!(sum_w > 0.0)) return;
  attack_release_step(alpha_, sum_wa / sum_w, best_w * dt, o_.attack_time_s > 0.0 ? o_.attack_time_s : o_.time_s,
                      o_.time_s);
  alpha_ = std::max(alpha_, 1.0);  // never below the calm day, so a gust starts from it
}

}  // namespace flexstereo::vision

#include "flexstereo/depth/estimate_matcher.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexstereo::depth {
namespace {

void require_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(std::string(name) + " must be positive and finite");
}

size_t history_capacity(const EstimateMatchOptions& o) {
  o.validate();
  // +1: a history of history_s at exactly the maximum rate holds both ends.
  return static_cast<size_t>(std::ceil(o.history_s * o.max_estimate_rate_hz)) + 1;
}

}  // namespace

void EstimateMatchOptions::validate() const {
  require_positive(history_s, "estimate_history_s");
  require_positive(max_gap_s, "max_estimate_gap_s");
  require_positive(max_estimate_rate_hz, "max_estimate_rate_hz");
  if (!(max_wait_s >= 0.0) || !std::isfinite(max_wait_s))
    throw std::invalid_argument("max_estimate_wait_s must be non-negative and finite");
  if (max_pending == 0) throw std::invalid_argument("max_pending must be at least 1");
}

EstimateMatcher::EstimateMatcher(const EstimateMatchOptions& options)
    : options_(options),
      max_gap_ns_(window_ns(options.max_gap_s)),
      max_wait_ns_(window_ns(options.max_wait_s)),
      estimates_(history_capacity(options), window_ns(options.history_s)) {}

void EstimateMatcher::set_max_wait_s(double s) {
  EstimateMatchOptions next = options_;
  next.max_wait_s = s;
  next.validate();
  options_ = next;
  max_wait_ns_ = window_ns(s);
}

std::optional<PairMatch> EstimateMatcher::match(int64_t t_pair_ns, int64_t waited_ns, const Pose& T_c1_c2_prior) const {
  const AtStamp<Pose> at = estimates_.at(t_pair_ns, max_gap_ns_);
  PairMatch m;
  m.lookup = at.status;
  if (at.ok()) {
    m.source = PairSource::kEstimate;
    m.T_c1_c2 = at.value;
    return m;
  }
  // Only a stamp the filter has not reached yet is worth waiting for; the others never come.
  const bool coming = at.status == StampLookup::kEmpty || at.status == StampLookup::kNotYet;
  if (coming && waited_ns < max_wait_ns_) return std::nullopt;
  if (options_.fallback_to_prior) {
    m.source = PairSource::kPrior;
    m.T_c1_c2 = T_c1_c2_prior;
  }
  return m;
}

}  // namespace flexstereo::depth

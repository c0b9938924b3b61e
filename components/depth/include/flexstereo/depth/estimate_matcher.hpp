#pragma once
// Which baseline estimate rectifies each stereo pair, and when (docs/depth.md, "Matching pairs to
// estimates"). No DDS: the stereo_depth component feeds the filter's estimates (T_c1_c2 at their
// stamps) and the pairs (capture stamp, the clock at arrival, an opaque payload) and polls with the
// clock, so the rule is unit-tested without a participant (tests/depth/test_estimate_matcher.cpp).
//
//  - A pair is rectified with T_c1_c2 at its capture stamp, looked up by common/stamped_history.hpp
//    in the estimates of the last history_s: the estimate itself at its stamp, else interpolated
//    between the two bracketing ones, which may be at most max_gap_s apart.
//  - A pair newer than the newest estimate (the filter has not reached its stamp yet) waits, at most
//    max_wait_s after it arrived. Pairs are decided in arrival order, so a waiting pair holds the
//    later ones; at most max_pending wait, one more drops the oldest.
//  - With no estimate (waited out, older than the history, a gap) the pair is rectified with the
//    prior mean when fallback_to_prior, else skipped.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "flexstereo/common/geometry.hpp"
#include "flexstereo/common/stamped_history.hpp"

namespace flexstereo::depth {

struct EstimateMatchOptions {
  double history_s = 3.0;    // estimate_history_s: estimates kept
  double max_gap_s = 0.1;    // max_estimate_gap_s: bracketing estimates at most this far apart
  double max_wait_s = 0.5;   // max_estimate_wait_s: how long a pair waits for the filter
  bool fallback_to_prior = false;
  // Sizes the preallocated history (history_s * this estimates); a faster source only shortens the
  // history. The filter publishes at its merged IMU rate (200 Hz for two 100 Hz IMUs).
  double max_estimate_rate_hz = 1000.0;
  // Pairs waiting for their estimate: the image_pair QoS's keep-last depth, what DDS would hold anyway.
  size_t max_pending = 4;

  void validate() const;  // throws std::invalid_argument naming the field
};

enum class PairSource : uint8_t { kEstimate, kPrior, kSkipped };

struct PairMatch {
  PairSource source = PairSource::kSkipped;
  StampLookup lookup = StampLookup::kEmpty;  // what the estimates said at the pair's stamp
  Pose T_c1_c2;                              // kEstimate, kPrior: rectify with this
};

/// The estimates and the decision for one pair.
class EstimateMatcher {
 public:
  explicit EstimateMatcher(const EstimateMatchOptions& options);

  /// False (and ignored) when not newer than the newest estimate: stale or duplicate.
  bool add_estimate(int64_t t_ns, const Pose& T_c1_c2) { return estimates_.push(t_ns, T_c1_c2); }
  /// The decision for a pair captured at t_pair_ns that has waited waited_ns; nullopt: keep waiting.
  std::optional<PairMatch> match(int64_t t_pair_ns, int64_t waited_ns, const Pose& T_c1_c2_prior) const;

  // Live parameters (max_estimate_wait_s, fallback_to_prior).
  void set_max_wait_s(double s);
  void set_fallback_to_prior(bool on) { options_.fallback_to_prior = on; }
  const EstimateMatchOptions& options() const { return options_; }
  const StampedHistory<Pose>& estimates() const { return estimates_; }

 private:
  EstimateMatchOptions options_;
  int64_t max_gap_ns_, max_wait_ns_;
  StampedHistory<Pose> estimates_;
};

/// EstimateMatcher with the pairs waiting for it, in arrival order; Pair is the caller's payload.
template <class Pair>
class PairMatcher {
 public:
  explicit PairMatcher(const EstimateMatchOptions& options) : matcher_(options) {}

  bool add_estimate(int64_t t_ns, const Pose& T_c1_c2) { return matcher_.add_estimate(t_ns, T_c1_c2); }

  /// Queues a pair captured at t_ns that arrived at now_ns (the clock poll() is given).
  void add_pair(int64_t t_ns, int64_t now_ns, Pair pair) {
    pending_.push_back({t_ns, now_ns, std::move(pair)});
    while (pending_.size() > matcher_.options().max_pending) {
      ++dropped_;
      pending_.pop_front();
    }
  }

  /// Decides the waiting pairs in arrival order at clock now_ns: decided(pair, match) for each, until
  /// one that still waits.
  template <class Decided>
  void poll(int64_t now_ns, const Pose& T_c1_c2_prior, Decided&& decided) {
    while (!pending_.empty()) {
      Pending& p = pending_.front();
      const std::optional<PairMatch> m = matcher_.match(p.t_ns, now_ns - p.arrived_ns, T_c1_c2_prior);
      if (!m) return;
      if (m->source == PairSource::kSkipped) ++skipped_;
      decided(p.pair, *m);
      pending_.pop_front();
    }
  }

  EstimateMatcher& matcher() { return matcher_; }
  const EstimateMatcher& matcher() const { return matcher_; }
  size_t pending() const { return pending_.size(); }
  uint64_t dropped() const { return dropped_; }  // pairs the backlog bound dropped
  uint64_t skipped() const { return skipped_; }  // pairs decided without an estimate or a fallback

 private:
  struct Pending {
    int64_t t_ns, arrived_ns;
    Pair pair;
  };
  EstimateMatcher matcher_;
  std::deque<Pending> pending_;
  uint64_t dropped_ = 0, skipped_ = 0;
};

}  // namespace flexstereo::depth

#pragma once
// The one "value at a stamp" rule of flexstereo: the ground-truth and estimate series of the dataset
// and evaluation, the filter's state history and the depth stage's baseline estimates all answer
// "what was it at t?" through bracket_stamp() below.
//
//  - A stamp equal to a sample's returns that sample itself (bit for bit, no interpolation).
//  - Between two samples the value is interpolated at s = (t - t_before) / (t_after - t_before).
//    Poses use interpolate(Pose, Pose, s) of geometry.hpp: slerp of the rotation (shortest arc) and a
//    linear position, which is not the SE(3) screw motion; over the few milliseconds between two
//    estimates the two differ by far less than the estimates' own error.
//  - Covariance rule: an interpolated value carries the covariance of the earlier sample (before),
//    not a blend. The earlier sample is a state the source already had at t; a blend of two
//    covariances is not the covariance of the slerped pose either, and between two filter steps
//    (<= 10 ms) the covariance changes by one propagation step, far below its own size.
//  - No answer says why (StampLookup): nothing yet, t newer than the newest sample (the source has
//    not reached t yet: worth waiting for), older than the oldest kept (never coming), or the two
//    bracketing samples further apart than the caller's max gap (the source was interrupted).
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include "flexstereo/common/geometry.hpp"

namespace flexstereo {

/// Why a lookup has, or has no, answer.
enum class StampLookup : uint8_t {
  kOk,      // t is a sample's stamp, or between two samples at most max_gap apart
  kEmpty,   // no sample yet
  kNotYet,  // t is newer than the newest sample
  kTooOld,  // t is older than the oldest sample kept
  kGap,     // the samples bracketing t are more than max_gap apart
};
const char* to_string(StampLookup s);  // "ok" | "empty" | "not yet" | "older than the history" | "gap"

/// max_gap_ns of a lookup without a gap limit; max_span_ns of a history bounded by capacity only.
inline constexpr int64_t kNoGapLimit = std::numeric_limits<int64_t>::max();
inline constexpr int64_t kNoSpanLimit = std::numeric_limits<int64_t>::max();

/// Seconds to a nanosecond window (gap, span), rounded; non-finite or beyond int64: no limit.
int64_t window_ns(double seconds);

/// Where t falls in a sequence of stamps.
struct StampBracket {
  StampLookup status = StampLookup::kEmpty;
  /// stamp(before) <= t < stamp(after) (kOk, kGap), or before == after at an exact stamp (kOk);
  /// kNotYet: before == after == the newest sample.
  size_t before = 0, after = 0;
  double s = 0.0;  // interpolation fraction in [0, 1); 0 at an exact stamp
  bool ok() const { return status == StampLookup::kOk; }
  bool exact() const { return ok() && before == after; }
};

/// Brackets t_ns among n stamps stamp_at(0) ... stamp_at(n - 1), non-decreasing, by binary search.
/// Where several samples share a stamp, the last of them is the sample at that stamp (the most
/// recent state there: the filter keeps one snapshot per IMU sample and two IMUs can share a stamp).
template <class StampAt>
StampBracket bracket_stamp(size_t n, int64_t t_ns, int64_t max_gap_ns, const StampAt& stamp_at) {
  StampBracket b;
  if (n == 0) return b;
  if (t_ns > stamp_at(n - 1)) {
    b.status = StampLookup::kNotYet;
    b.before = b.after = n - 1;
    return b;
  }
  if (t_ns < stamp_at(0)) {
    b.status = StampLookup::kTooOld;
    return b;
  }
  size_t lo = 0, hi = n - 1;  // stamp(lo) <= t < stamp(hi), unless t is the newest stamp
  if (stamp_at(hi) <= t_ns) {
    lo = hi;
  } else {
    while (hi - lo > 1) {
      const size_t mid = lo + (hi - lo) / 2;
      (stamp_at(mid) <= t_ns ? lo : hi) = mid;
    }
  }
  const int64_t t_lo = stamp_at(lo);
  b.before = lo;
  if (t_lo == t_ns) {
    b.after = lo;
    b.status = StampLookup::kOk;
    return b;
  }
  b.after = lo + 1;
  const int64_t t_hi = stamp_at(b.after);
  if (t_hi - t_lo > max_gap_ns) {
    b.status = StampLookup::kGap;
    return b;
  }
  b.s = double(t_ns - t_lo) / double(t_hi - t_lo);
  b.status = StampLookup::kOk;
  return b;
}

/// A value looked up at a stamp; `value` is meaningful only when ok().
template <class T>
struct AtStamp {
  StampLookup status = StampLookup::kEmpty;
  T value{};
  bool ok() const { return status == StampLookup::kOk; }
};

/// The interpolate(a, b, s) overload of a value type (interpolate(Pose, Pose, s) for poses).
struct Interpolate {
  template <class T>
  T operator()(const T& a, const T& b, double s) const {
    return interpolate(a, b, s);
  }
};

/// The value at t_ns over any stamp-sorted sequence: value_at(i) itself at an exact stamp, else
/// interp(value_at(before), value_at(after), s).
template <class T, class StampAt, class ValueAt, class Interp = Interpolate>
AtStamp<T> value_at_stamp(size_t n, int64_t t_ns, int64_t max_gap_ns, const StampAt& stamp_at,
                          const ValueAt& value_at, const Interp& interp = Interpolate()) {
  const StampBracket b = bracket_stamp(n, t_ns, max_gap_ns, stamp_at);
  AtStamp<T> out;
  out.status = b.status;
  if (b.exact()) out.value = value_at(b.before);
  else if (b.ok()) out.value = interp(value_at(b.before), value_at(b.after), b.s);
  return out;
}

/// Stamped samples with strictly increasing stamps, oldest first, in a ring preallocated at
/// construction: pushes never allocate. Bounded by `capacity` (the oldest is evicted when full) and
/// by `max_span_ns` (samples older than newest - max_span_ns are evicted; the newest always stays).
template <class T>
class StampedHistory {
 public:
  struct Sample {
    int64_t t_ns = 0;
    T value{};
  };

  /// Throws std::invalid_argument for capacity 0 or a negative span.
  explicit StampedHistory(size_t capacity, int64_t max_span_ns = kNoSpanLimit) : max_span_ns_(max_span_ns) {
    if (capacity == 0) throw std::invalid_argument("StampedHistory: capacity must be at least 1");
    if (max_span_ns < 0) throw std::invalid_argument("StampedHistory: negative time span");
    ring_.resize(capacity);
  }

  /// Appends (t_ns, value) when t_ns is newer than the newest sample. A stamp at or before the newest
  /// is refused (returns false, nothing changes): a duplicate or stale sample never rewrites history
  /// that lookups may already have answered from.
  bool push(int64_t t_ns, const T& value) {
    if (size_ > 0 && t_ns <= newest().t_ns) return false;
    Sample& slot = ring_[(head_ + size_) % ring_.size()];
    slot.t_ns = t_ns;
    slot.value = value;
    if (size_ < ring_.size()) ++size_;
    else head_ = (head_ + 1) % ring_.size();
    while (size_ > 1 && t_ns - oldest().t_ns > max_span_ns_) pop_oldest();
    return true;
  }

  void clear() { head_ = size_ = 0; }
  bool empty() const { return size_ == 0; }
  size_t size() const { return size_; }
  size_t capacity() const { return ring_.size(); }
  int64_t max_span_ns() const { return max_span_ns_; }
  /// i = 0 is the oldest sample.
  const Sample& operator[](size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  const Sample& oldest() const { return (*this)[0]; }
  const Sample& newest() const { return (*this)[size_ - 1]; }

  StampBracket bracket(int64_t t_ns, int64_t max_gap_ns = kNoGapLimit) const {
    return bracket_stamp(size_, t_ns, max_gap_ns, [this](size_t i) { return (*this)[i].t_ns; });
  }

  /// The value at t_ns (the rule at the top of this file); interp(a, b, s) between samples.
  template <class Interp = Interpolate>
  AtStamp<T> at(int64_t t_ns, int64_t max_gap_ns = kNoGapLimit, const Interp& interp = Interpolate()) const {
    return value_at_stamp<T>(
        size_, t_ns, max_gap_ns, [this](size_t i) { return (*this)[i].t_ns; },
        [this](size_t i) -> const T& { return (*this)[i].value; }, interp);
  }

 private:
  void pop_oldest() {
    head_ = (head_ + 1) % ring_.size();
    --size_;
  }

  std::vector<Sample> ring_;
  size_t head_ = 0, size_ = 0;
  int64_t max_span_ns_;
};

/// The covariance rule above, named at each call site: the earlier sample's.
template <class Cov>
const Cov& interpolated_covariance(const Cov& before, const Cov& /*after*/) {
  return before;
}

}  // namespace flexstereo

#pragma once
// Passes at most `rate_hz` of a stream on a grid of its capture stamps: a sample passes when it is the
// first in its period [k/rate, (k+1)/rate). Unlike "at least 1/rate since the last one", camera jitter
// neither skips nor doubles samples and the mean output rate is exactly `rate_hz` (20 Hz -> 7 Hz gives
// 7 Hz, not 6.67). A stamp going backwards (replayed or restarted source) restarts the grid.
#include <cstdint>
#include <stdexcept>

namespace flexstereo::depth {

class StampDecimator {
 public:
  /// rate_hz 0: everything passes.
  explicit StampDecimator(double rate_hz = 0.0) {
    if (!(rate_hz >= 0.0)) throw std::invalid_argument("StampDecimator: rate must be >= 0 Hz");
    period_ns_ = rate_hz > 0.0 ? static_cast<int64_t>(1e9 / rate_hz) : 0;
  }

  bool pass(int64_t t_ns) {
    if (period_ns_ == 0) return true;
    const int64_t slot = floor_div(t_ns, period_ns_);
    if (any_ && slot <= last_slot_ && t_ns >= last_ns_) return false;
    any_ = true;
    last_slot_ = slot;
    last_ns_ = t_ns;
    return true;
  }

 private:
  static int64_t floor_div(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

  int64_t period_ns_ = 0, last_ns_ = 0, last_slot_ = 0;
  bool any_ = false;  // a sample has passed
};

}  // namespace flexstereo::depth

#include "flexstereo/common/stamped_history.hpp"

#include <cmath>

namespace flexstereo {

const char* to_string(StampLookup s) {
  switch (s) {
    case StampLookup::kOk: return "ok";
    case StampLookup::kEmpty: return "empty";
    case StampLookup::kNotYet: return "not yet";
    case StampLookup::kTooOld: return "older than the history";
    case StampLookup::kGap: return "gap";
  }
  return "unknown";
}

int64_t window_ns(double seconds) {
  const double ns = std::round(seconds * 1e9);
  // 2^63 is the first double past int64's range.
  if (!std::isfinite(ns) || ns >= 9223372036854775808.0) return kNoGapLimit;
  return static_cast<int64_t>(ns);
}

}  // namespace flexstereo

#include "flexstereo/sync/pairing.hpp"

#include <cmath>
#include <stdexcept>

namespace flexstereo::sync {

const char* to_string(SyncPolicy p) { return p == SyncPolicy::kExact ? "exact" : "approximate"; }

SyncPolicy sync_policy_from_string(const std::string& s) {
  if (s == "exact") return SyncPolicy::kExact;
  if (s == "approximate") return SyncPolicy::kApproximate;
  throw std::invalid_argument("sync policy '" + s + "' unknown (exact | approximate)");
}

SyncOptions SyncOptions::from_config(const ConfigNode& c) {
  SyncOptions o;
  const std::string policy = c.get<std::string>("policy", to_string(o.policy));
  try {
    o.policy = sync_policy_from_string(policy);
  } catch (const std::exception& e) {
    throw c.error("policy", e.what());
  }
  o.tolerance_s = c.get_in_range("tolerance_s", o.tolerance_s, 0.0, 1.0);
  o.queue_size = c.get_int_in_range("queue_size", o.queue_size, 1, 1000);
  if (o.policy == SyncPolicy::kApproximate && !(o.tolerance_s > 0.0))
    throw c.error("tolerance_s", "must be > 0 with policy approximate (policy exact pairs equal stamps)");
  return o;
}

void SyncOptions::validate() const {
  if (!(tolerance_s >= 0.0 && tolerance_s <= 1.0)) throw std::invalid_argument("sync tolerance_s must lie in [0, 1] s");
  if (policy == SyncPolicy::kApproximate && !(tolerance_s > 0.0))
    throw std::invalid_argument("sync tolerance_s must be > 0 with policy approximate");
  if (queue_size < 1 || queue_size > 1000) throw std::invalid_argument("sync queue_size must lie in 1..1000");
}

int64_t SyncOptions::tolerance_ns() const {
  return policy == SyncPolicy::kExact ? 0 : static_cast<int64_t>(std::llround(tolerance_s * 1e9));
}

}  // namespace flexstereo::sync

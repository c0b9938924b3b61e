#include "flexstereo/common/measurements.hpp"

namespace flexstereo {

const char* to_string(VisionStatus s) {
  switch (s) {
    case VisionStatus::kAccepted: return "accepted";
    case VisionStatus::kRejectedGate: return "rejected_gate";
    case VisionStatus::kFeaturePoor: return "feature_poor";
    case VisionStatus::kDegenerate: return "degenerate";
    case VisionStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

std::optional<VisionStatus> vision_status_from_code(uint8_t code) {
  if (code > static_cast<uint8_t>(VisionStatus::kInvalidInput)) return std::nullopt;
  return static_cast<VisionStatus>(code);
}

const char* to_string(HealthStatus s) {
  switch (s) {
    case HealthStatus::kOk: return "ok";
    case HealthStatus::kDegraded: return "degraded";
    case HealthStatus::kReset: return "reset";
    case HealthStatus::kUninitialized: return "uninitialized";
  }
  return "unknown";
}

std::optional<HealthStatus> health_status_from_code(uint8_t code) {
  if (code > static_cast<uint8_t>(HealthStatus::kReset)) return std::nullopt;
  return static_cast<HealthStatus>(code);
}

}  // namespace flexstereo

#pragma once
// `flexstereo health`: a verdict on the components' /diagnostics (the container images' healthcheck).
// Without DDS: the CLI feeds the latest status per name (stats.hpp's DiagnosticEntry).
#include <map>
#include <string>
#include <vector>

#include "flexstereo/monitor/stats.hpp"

namespace flexstereo::monitor {

struct HealthOptions {
  std::vector<std::string> required;  ///< status names (components' /ns/name) that must report
  int max_level = 1;                  ///< worst level still healthy: 1 = WARN (ERROR and STALE are not)
};

struct HealthVerdict {
  bool healthy = false;
  bool complete = false;            ///< every required name has reported (with no names: any one has)
  std::vector<std::string> lines;   ///< one per required name (or per status): "NAME LEVEL[: message]"
};

/// Healthy when every required name has reported with a level ≤ max_level; with no required names,
/// when at least one status arrived and none is worse.
HealthVerdict evaluate_health(const std::map<std::string, DiagnosticEntry>& latest, const HealthOptions& o);

}  // namespace flexstereo::monitor

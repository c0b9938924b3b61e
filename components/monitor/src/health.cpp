#include "flexstereo/monitor/health.hpp"

namespace flexstereo::monitor {

HealthVerdict evaluate_health(const std::map<std::string, DiagnosticEntry>& latest, const HealthOptions& o) {
  HealthVerdict v;
  std::vector<std::string> names;
  for (const auto& n : o.required)
    if (!n.empty()) names.push_back(n);  // an empty list item names nothing
  if (names.empty())
    for (const auto& [name, d] : latest) names.push_back(name);
  v.complete = !names.empty();
  v.healthy = v.complete;
  for (const auto& name : names) {
    const auto it = latest.find(name);
    if (it == latest.end()) {
      v.complete = v.healthy = false;
      v.lines.push_back(name + " silent");
      continue;
    }
    const DiagnosticEntry& d = it->second;
    if (d.level > o.max_level) v.healthy = false;
    v.lines.push_back(name + " " + level_name(d.level) + (d.level > 0 && !d.message.empty() ? ": " + d.message : ""));
  }
  return v;
}

}  // namespace flexstereo::monitor

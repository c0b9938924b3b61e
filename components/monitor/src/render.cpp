#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>

#include "flexstereo/monitor/stats.hpp"

namespace flexstereo::monitor {
namespace {

std::string fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}
std::string pad(const std::string& s, std::size_t w) { return s.size() >= w ? s + " " : s + std::string(w - s.size(), ' '); }

nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}
nlohmann::json percentiles(const Percentiles& p) { return {{"n", p.n}, {"p50", p.p50_ms}, {"p99", p.p99_ms}}; }

}  // namespace

std::string render_json(const Snapshot& s) {
  nlohmann::json j;
  j["time_s"] = double(s.now_ns) * 1e-9;
  j["participants"] = s.participants;
  j["topics"] = nlohmann::json::array();
  for (const auto& t : s.topics) {
    nlohmann::json r = {{"topic", t.topic}, {"type", t.type}, {"writers", t.writers}, {"readers", t.readers},
                        {"reliable", t.reliable}, {"transient_local", t.transient_local},
                        {"subscribed", t.stats != nullptr}};
    if (!t.skipped.empty()) r["skipped"] = t.skipped;
    if (t.stats) {
      r["count"] = t.stats->count();
      r["historical"] = t.stats->historical();
      r["rate_hz"] = t.stats->rate_hz(s.now_ns);
      r["latency_ms"] = percentiles(t.stats->transport_latency());
      r["stamp_age_ms"] = percentiles(t.stats->stamp_age());
      r["lost"] = t.stats->lost();
      r["seq_gaps"] = t.stats->seq_gaps();
    }
    j["topics"].push_back(r);
  }
  if (s.prior) {
    j["prior"] = {{"sigma_rot_deg", vec(s.prior->sigma.head<3>() * (180.0 / M_PI))},
                  {"sigma_pos_mm", vec(s.prior->sigma.tail<3>() * 1e3)}};
  }
  if (s.prior && s.estimate_T_i1_i2) {
    const Deviation d = deviation(*s.prior, *s.estimate_T_i1_i2);
    j["deviation"] = {{"rot_deg", vec(d.rot_deg)}, {"pos_mm", vec(d.pos_mm)}, {"in_sigma", vec(d.in_sigma)},
                      {"max_abs_sigma", d.max_abs_sigma}};
  }
  if (s.health) {
    const FilterHealth& h = *s.health;
    j["filter"] = {{"status", h.status}, {"mode", h.mode}, {"sources", h.sources}, {"nis_vision", h.nis_vision},
                   {"max_sigma_rot_deg", h.max_sigma_rot_deg}, {"max_sigma_pos_mm", h.max_sigma_pos_mm},
                   {"imu_rejected", h.imu_rejected}, {"vision_rejected", h.vision_rejected}, {"resets", h.resets}};
  }
  if (s.obstacle) {
    const Obstacle& o = *s.obstacle;
    j["obstacle"] = {{"valid", o.valid}, {"nearest_depth_m", o.nearest_depth_m}, {"azimuth_deg", o.azimuth_deg},
                     {"elevation_deg", o.elevation_deg}, {"median_depth_m", o.median_depth_m},
                     {"valid_fraction", o.valid_fraction}, {"frame_seq", o.frame_seq}};
  }
  j["diagnostics"] = nlohmann::json::object();
  for (const auto& [name, d] : s.diagnostics) j["diagnostics"][name] = {{"level", level_name(d.level)}, {"message", d.message}};
  return j.dump();
}

std::string render_text(const Snapshot& s, bool ansi) {
  std::ostringstream o;
  if (ansi) o << "\033[H\033[2J";
  const std::time_t t = std::time_t(s.now_ns / 1'000'000'000);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", std::gmtime(&t));
  o << "flexstereo monitor  " << when << " UTC  " << s.participants.size() << " remote participants, "
    << s.topics.size() << " topics\n";
  o << pad("topic", 38) << pad("type", 46) << pad("rate Hz", 9) << pad("lat p50/p99 ms", 16) << pad("age p50 ms", 11)
    << "lost/gaps\n";
  for (const auto& r : s.topics) {
    o << pad(r.topic, 38) << pad(r.type, 46);
    if (!r.stats) {
      o << "(" << (r.skipped.empty() ? "not subscribed" : r.skipped) << ")\n";
      continue;
    }
    const Percentiles lat = r.stats->transport_latency(), age = r.stats->stamp_age();
    o << pad(fmt("%.1f", r.stats->rate_hz(s.now_ns)), 9)
      << pad(lat.n ? fmt("%.2f", lat.p50_ms) + "/" + fmt("%.2f", lat.p99_ms) : "-", 16)
      << pad(age.n ? fmt("%.1f", age.p50_ms) : "-", 11) << r.stats->lost() << "/" << r.stats->seq_gaps()
      << (r.stats->count() == 0 ? "  (no data yet)" : "") << "\n";
  }
  if (s.prior && s.estimate_T_i1_i2) {
    const Deviation d = deviation(*s.prior, *s.estimate_T_i1_i2);
    const char* rot[] = {"roll", "pitch", "yaw"};
    const char* pos[] = {"x", "y", "z"};
    o << "baseline - prior mean:";
    for (int i = 0; i < 3; ++i) o << "  " << rot[i] << " " << fmt("%+.3f", d.rot_deg[i]) << " deg (" << fmt("%+.1f", d.in_sigma[i]) << " sigma)";
    o << "\n                      ";
    for (int i = 0; i < 3; ++i) o << "  " << pos[i] << " " << fmt("%+.1f", d.pos_mm[i]) << " mm (" << fmt("%+.1f", d.in_sigma[3 + i]) << " sigma)";
    o << "\n";
  } else {
    o << "baseline - prior mean: " << (s.prior ? "no estimate yet" : "no prior received yet") << "\n";
  }
  if (s.health) {
    const FilterHealth& h = *s.health;
    o << "filter: " << h.status << "  mode " << h.mode << "  sources";
    for (const auto& x : h.sources) o << " " << x;
    o << "  NIS " << fmt("%.2f", h.nis_vision) << "  max sigma " << fmt("%.3f", h.max_sigma_rot_deg) << " deg "
      << fmt("%.1f", h.max_sigma_pos_mm) << " mm  rejected imu " << h.imu_rejected << " vision " << h.vision_rejected
      << "  resets " << h.resets << "\n";
  }
  if (s.obstacle) {
    const Obstacle& b = *s.obstacle;
    if (b.valid)
      o << "obstacle: nearest " << fmt("%.1f", b.nearest_depth_m) << " m  az " << fmt("%+.1f", b.azimuth_deg) << " deg  el "
        << fmt("%+.1f", b.elevation_deg) << " deg  median " << fmt("%.1f", b.median_depth_m) << " m  valid "
        << fmt("%.0f", 100.0 * b.valid_fraction) << " %  (frame " << b.frame_seq << ")\n";
    else
      o << "obstacle: no valid depth (frame " << b.frame_seq << ")\n";
  }
  if (!s.diagnostics.empty()) {
    o << "diagnostics:";
    for (const auto& [name, d] : s.diagnostics)
      o << "  " << name << " " << level_name(d.level) << (d.level > 0 && !d.message.empty() ? ": " + d.message : "");
    o << "\n";
  }
  return o.str();
}

}  // namespace flexstereo::monitor

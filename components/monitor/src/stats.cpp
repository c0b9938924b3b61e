#include "flexstereo/monitor/stats.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "flexstereo/common/measurements.hpp"
#include "flexstereo/common/stats.hpp"

namespace flexstereo::monitor {

void TopicStats::add(int64_t source_ns, int64_t reception_ns, std::optional<int64_t> header_stamp_ns,
                     uint64_t lost_before, std::optional<uint64_t> sequence) {
  ++count_;
  lost_ += lost_before;
  times_.push_back(reception_ns);
  auto keep = [this](std::deque<double>& d, double v) {
    d.push_back(v);
    while (d.size() > o_.latency_samples) d.pop_front();
  };
  const bool history = source_ns > 0 && source_ns < subscribed_ns_;
  historical_ += history;
  if (source_ns > 0 && !history) keep(transport_ms_, double(reception_ns - source_ns) * 1e-6);
  if (!history && header_stamp_ns && *header_stamp_ns > 0 &&
      std::abs(double(reception_ns - *header_stamp_ns)) <= o_.max_stamp_age_s * 1e9)
    keep(stamp_ms_, double(reception_ns - *header_stamp_ns) * 1e-6);
  if (sequence) {
    if (last_seq_ && *sequence > *last_seq_ + 1) seq_gaps_ += *sequence - *last_seq_ - 1;
    last_seq_ = sequence;  // a restart (lower number) starts counting again
  }
  prune(reception_ns);
}

void TopicStats::prune(int64_t now_ns) const {
  const int64_t from = now_ns - int64_t(o_.rate_window_s * 1e9);
  while (!times_.empty() && times_.front() < from) times_.pop_front();
}

double TopicStats::rate_hz(int64_t now_ns) const {
  prune(now_ns);
  if (times_.size() < 2 || times_.back() <= times_.front()) return 0.0;
  return double(times_.size() - 1) / (double(times_.back() - times_.front()) * 1e-9);
}

Percentiles TopicStats::summarise(const std::deque<double>& v) const {
  Percentiles p;
  p.n = v.size();
  if (v.empty()) return p;
  const std::vector<double> all(v.begin(), v.end());
  p.p50_ms = percentile(all, 0.50);
  p.p99_ms = percentile(all, 0.99);
  return p;
}

std::optional<int64_t> header_stamp_ns(const uint8_t* cdr, std::size_t size) {
  if (size < 12) return std::nullopt;
  const bool little = cdr[1] & 1;  // encapsulation kind: 0x0001 CDR_LE, 0x0000 CDR_BE
  auto u32 = [&](std::size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(cdr[at + (little ? i : 3 - i)]) << (8 * i);
    return v;
  };
  return int64_t(int32_t(u32(4))) * 1'000'000'000 + int64_t(u32(8));
}

bool starts_with_header(const std::string& ros_type) {
  static const std::set<std::string> stamped = {
      "diagnostic_msgs/msg/DiagnosticArray",   "flexstereo_msgs/msg/BaselineEstimate",
      "flexstereo_msgs/msg/BaselinePrior",     "flexstereo_msgs/msg/DepthSummary",
      "flexstereo_msgs/msg/StereoImagePair",   "flexstereo_msgs/msg/VisualRelativePose",
      "geometry_msgs/msg/PoseWithCovarianceStamped", "geometry_msgs/msg/TransformStamped",
      "sensor_msgs/msg/CameraInfo",            "sensor_msgs/msg/CompressedImage",
      "sensor_msgs/msg/Image",                 "sensor_msgs/msg/Imu",
      "sensor_msgs/msg/PointCloud2",           "stereo_msgs/msg/DisparityImage"};
  return stamped.count(ros_type) > 0;
}

Deviation deviation(const BaselinePrior& prior, const Pose& T) {
  const Vec6 d = pose_error(prior.T_mu, T);
  Deviation out;
  out.rot_deg = d.head<3>() * (180.0 / M_PI);
  out.pos_mm = d.tail<3>() * 1e3;
  out.in_sigma = d.cwiseQuotient(prior.sigma);
  out.max_abs_sigma = out.in_sigma.cwiseAbs().maxCoeff();
  return out;
}

// The message's constant name (OK, DEGRADED, ...), as the other codes of the report (sources, levels).
std::string status_name(uint8_t s) {
  const auto h = health_status_from_code(s);
  if (!h) return "UNKNOWN(" + std::to_string(s) + ")";
  std::string name = to_string(*h);
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return char(std::toupper(c)); });
  return name;
}

std::vector<std::string> source_names(uint8_t s) {
  std::vector<std::string> out;
  const char* names[] = {"IMU1", "IMU2", "VISION", "PRIOR"};
  for (int b = 0; b < 4; ++b)
    if (s & (1 << b)) out.push_back(names[b]);
  return out;
}

std::string level_name(int level) {
  switch (level) {
    case 0: return "OK";
    case 1: return "WARN";
    case 2: return "ERROR";
    case 3: return "STALE";
    default: return "LEVEL" + std::to_string(level);
  }
}

}  // namespace flexstereo::monitor

// read_flown_recording: the MCAP of the path that flies -> estimates, covariances, health, depth maps.
#include "flown_recording.hpp"

#include <algorithm>
#include <memory>
#include <optional>
#include <stdexcept>
#include <tuple>

#include "flexstereo/core/cdr.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/filter/relative_ekf.hpp"
#include "flexstereo/record/mcap.hpp"
#include <spdlog/spdlog.h>

namespace flexstereo::eval {
namespace {

constexpr const char* kEstimateType = "flexstereo_msgs/msg/BaselineEstimate";
constexpr const char* kImageType = "sensor_msgs/msg/Image";
constexpr const char* kSummaryType = "flexstereo_msgs/msg/DepthSummary";
constexpr const char* kVisionType = "flexstereo_msgs/msg/VisualRelativePose";
constexpr const char* kDiagnosticsType = "diagnostic_msgs/msg/DiagnosticArray";

struct Where {
  size_t chunk, index;
};

struct TimedEstimate {
  int64_t t_ns;
  Pose T;
  Mat6 cov;
};

// A status code's name, or "code N" for one the message does not define (counted, never dropped).
template <class Status>
std::string status_name(const std::optional<Status>& s, uint8_t code) {
  return s ? to_string(*s) : "code " + std::to_string(code);
}

}  // namespace

FlownRecording read_flown_recording(const std::string& path, const EvalOptions& o) {
  auto reader = std::make_shared<record::Reader>(path);
  for (const std::string& w : reader->warnings()) spdlog::warn("eval: {}", w);  // cut short, summary missing
  const std::string what = "eval: " + path + ": ";

  FlownRecording out;
  FlownRecord& rec = out.record;
  rec.counts.source = path;
  rec.depth_config = o.recorded_depth_config;
  std::map<std::string, std::string> topic_of_mode;
  std::map<std::string, std::vector<TimedEstimate>> series;
  std::vector<std::pair<int64_t, Where>> depth;
  bool depth_topic_seen = false;

  for (size_t ci = 0; ci < reader->chunks().size(); ++ci) {
    const std::vector<record::Message> msgs = reader->chunk_messages(reader->chunks()[ci]);
    for (size_t j = 0; j < msgs.size(); ++j) {
      const record::Message& m = msgs[j];
      const auto ch = reader->channels().find(m.channel_id);
      if (ch == reader->channels().end()) throw std::runtime_error(what + "a message names unknown channel " + std::to_string(m.channel_id));
      const auto sc = reader->schemas().find(ch->second.schema_id);
      const std::string type = sc == reader->schemas().end() ? "" : sc->second.name;
      const std::string& topic = ch->second.topic;
      if (ch->second.message_encoding != "cdr") continue;
      const uint8_t* d = m.data.data();
      const size_t n = m.data.size();
      if (type == kEstimateType) {
        const auto e = core::decode_cdr<msg::BaselineEstimate>(d, n, topic);
        const std::string& mode = e.mode();
        const auto [it, fresh] = topic_of_mode.emplace(mode, topic);
        if (!fresh && it->second != topic)
          throw std::runtime_error(what + "mode '" + mode + "' is published on both " + it->second + " and " + topic);
        series[mode].push_back({msg::to_ns(e.header().stamp()), core::from_pose_msg(e.pose_i1_i2().pose()),
                                core::from_ros_covariance(e.pose_i1_i2().covariance())});
        ++rec.status_counts[mode][status_name(health_status_from_code(e.status()), e.status())];
      } else if (type == kImageType && topic == o.recorded_depth_topic) {
        depth_topic_seen = true;
        const auto img = core::decode_cdr<msg::Image>(d, n, topic);
        depth.push_back({msg::to_ns(img.header().stamp()), {ci, j}});
      } else if (type == kSummaryType) {
        ++rec.counts.depth_summaries;
      } else if (type == kVisionType) {
        ++rec.counts.vision_measurements;
        const auto v = core::decode_cdr<msg::VisualRelativePose>(d, n, topic);
        ++rec.counts.vision_status[status_name(vision_status_from_code(v.status()), v.status())];
      } else if (type == kDiagnosticsType) {
        const auto a = core::decode_cdr<msg::DiagnosticArray>(d, n, topic);
        ++rec.counts.diagnostics;
        rec.counts.diagnostics_not_ok += std::any_of(a.status().begin(), a.status().end(), [](const auto& s) { return s.level() > 0; });
      }
    }
  }
  if (series.empty()) throw std::runtime_error(what + "no " + std::string(kEstimateType) + " messages");

  for (auto& [mode, s] : series) {
    std::stable_sort(s.begin(), s.end(), [](const TimedEstimate& a, const TimedEstimate& b) { return a.t_ns < b.t_ns; });
    auto& est = out.estimates[mode];
    auto& cov = rec.cov_theta_p[mode];
    for (const TimedEstimate& e : s) {
      if (!est.empty() && e.t_ns <= est.back().t_ns) {
        ++out.dropped_out_of_order;
        continue;
      }
      est.push_back({e.t_ns, e.T});
      cov.push_back(e.cov);
    }
  }

  std::sort(depth.begin(), depth.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  depth.erase(std::unique(depth.begin(), depth.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
              depth.end());
  auto index = std::make_shared<std::map<int64_t, Where>>();
  for (const auto& [t, w] : depth) {
    rec.depth_stamps.push_back(t);
    index->emplace(t, w);
  }
  if (!depth_topic_seen) {
    spdlog::warn("eval: {} has no {} on {}: depth is recomputed offline for every configuration", path, kImageType,
                 o.recorded_depth_topic);
  }
  const std::string topic = o.recorded_depth_topic;
  rec.load_depth = [reader, index, topic, what](int64_t t) {
    const auto it = index->find(t);
    if (it == index->end()) throw std::runtime_error(what + "no depth map at t=" + std::to_string(t));
    const std::vector<record::Message> msgs = reader->chunk_messages(reader->chunks()[it->second.chunk]);
    const record::Message& m = msgs.at(it->second.index);
    const auto img = core::decode_cdr<msg::Image>(m.data.data(), m.data.size(), topic);
    if (img.encoding() != "32FC1")
      throw std::runtime_error(what + "the depth map at t=" + std::to_string(t) + " is " + img.encoding() + ", not 32FC1");
    return core::view_image_msg(img).clone();
  };
  return out;
}

}  // namespace flexstereo::eval

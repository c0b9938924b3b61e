// monitor: lists every topic on the domain (TopicGraph) with rate, latency and drops, and shows the live
// baseline against the prior's σ, filter health, obstacle summary and diagnostics (flexstereo_monitor).
// Topics are subscribed as discovery finds their writers, with a reader QoS the writers can match
// (best-effort reader for a best-effort writer, transient local only for latched topics). Heavy types
// (image pairs, raw images, point clouds) are listed but not subscribed unless `all` (a thin radio link).
// Parameters: docs/monitor.md.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <set>

#include "flexstereo/core/component.hpp"
#include "flexstereo/monitor/components.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/monitor/stats.hpp"

namespace flexstereo::monitor {
namespace {

struct MonitorOptions {
  double period_s = 1.0;            // report period
  double duration_s = 0.0;          // stop (exit 0) after this long; 0 = until interrupted
  bool once = false;                // print only the final report (with duration_s, else after one period)
  bool json = false;                // one JSON object per line instead of text
  bool all = false;                 // subscribe heavy types too
  double discovery_period_s = 0.2;  // how often the topic graph is checked for new topics
  std::set<std::string> heavy_types = {"flexstereo_msgs/msg/StereoImagePair", "sensor_msgs/msg/Image",
                                       "sensor_msgs/msg/PointCloud2", "stereo_msgs/msg/DisparityImage"};
  StatsOptions stats;
};

struct TopicState {
  std::string type;
  std::size_t writers = 0, readers = 0;
  bool reliable = false, transient_local = false;
  std::string skipped;
  std::unique_ptr<TopicStats> stats;
  std::unique_ptr<core::SubscriptionBase> sub;
};

class Monitor : public core::Component {
 public:
  explicit Monitor(core::Context& ctx) : Component(ctx) {
    const ConfigNode& p = ctx.params();
    o_.period_s = p.get_in_range("period_s", o_.period_s, 0.05, 3600.0);
    o_.duration_s = p.get_in_range("duration_s", o_.duration_s, 0.0, 1e7);
    o_.once = p.get<bool>("once", o_.once);
    o_.json = p.get<bool>("json", o_.json);
    o_.all = p.get<bool>("all", o_.all);
    o_.discovery_period_s = p.get_in_range("discovery_period_s", o_.discovery_period_s, 0.01, 60.0);
    if (p.has("heavy_types")) {
      const auto v = p.get<std::vector<std::string>>("heavy_types", {});
      o_.heavy_types = std::set<std::string>(v.begin(), v.end());
    }
    o_.stats.rate_window_s = p.get_in_range("rate_window_s", o_.stats.rate_window_s, 0.1, 600.0);
    o_.stats.latency_samples = std::size_t(p.get_int_in_range("latency_samples", int(o_.stats.latency_samples), 1, 1 << 20));
    o_.stats.max_stamp_age_s = p.get_in_range("max_stamp_age_s", o_.stats.max_stamp_age_s, 0.0, 1e9);
    estimate_topic_ = ctx.topic(p.get<std::string>("estimate_topic", "baseline"));
    prior_topic_ = ctx.topic(p.get<std::string>("prior_topic", "prior"));
    summary_topic_ = ctx.topic(p.get<std::string>("summary_topic", "depth/summary"));
    diagnostics_topic_ = ctx.topic(p.get<std::string>("diagnostics_topic", "/diagnostics"));
    ansi_ = !o_.json && ::isatty(STDOUT_FILENO);
    if (o_.duration_s > 0.0) reports_left_ = std::max<int64_t>(1, int64_t(std::ceil(o_.duration_s / o_.period_s - 1e-9)));
    else if (o_.once) reports_left_ = 1;
    ctx.create_timer(std::chrono::nanoseconds(int64_t(o_.discovery_period_s * 1e9)), [this] { discover(); });
    ctx.create_timer(std::chrono::nanoseconds(int64_t(o_.period_s * 1e9)), [this] { report(); });
    discover();
  }

 private:
  /// Reader role the topic's writers can all match.
  std::string role_for(const TopicState& t) const {
    const bool large = o_.heavy_types.count(t.type) || core::default_large_types().count(t.type);
    return core::ReaderRoles{}.for_offered(t.reliable, t.transient_local, large);
  }

  void discover() {
    const auto& graph = ctx_.participant().topic_graph();
    if (graph.version() == graph_version_) return;
    graph_version_ = graph.version();
    std::map<std::string, TopicState> now;
    for (const auto& e : graph.endpoints()) {
      if (e.ros_topic.empty() || (e.local && !e.writer)) continue;  // not ROS, or a reader of this process
      TopicState& t = now[e.ros_topic];
      if (t.type.empty()) t.type = e.ros_type.empty() ? e.dds_type : e.ros_type;
      if (e.writer) {
        t.reliable = t.writers == 0 ? e.reliable : t.reliable && e.reliable;
        t.transient_local = t.writers == 0 ? e.transient_local : t.transient_local && e.transient_local;
        ++t.writers;
      } else {
        ++t.readers;
      }
    }
    for (auto& [name, fresh] : now) {
      TopicState& t = topics_[name];
      t.writers = fresh.writers;
      t.readers = fresh.readers;
      if (t.sub || fresh.writers == 0) continue;  // subscribe once, when a writer shows its QoS
      t.type = fresh.type;
      t.reliable = fresh.reliable;
      t.transient_local = fresh.transient_local;
      subscribe(name, t);
    }
    for (auto& [name, t] : topics_)
      if (!now.count(name)) t.writers = t.readers = 0;
  }

  void subscribe(const std::string& topic, TopicState& t) {
    if (!core::has_raw_type_support(t.type)) {
      t.skipped = "no type support";
      return;
    }
    if (!o_.all && o_.heavy_types.count(t.type)) {
      t.skipped = "heavy type, --all subscribes";
      return;
    }
    t.skipped.clear();
    t.stats = std::make_unique<TopicStats>(o_.stats, core::Context::now_ns());
    TopicStats* st = t.stats.get();
    const std::string role = role_for(t);
    try {
      if (topic == estimate_topic_ && t.type == "flexstereo_msgs/msg/BaselineEstimate") {
        t.sub = ctx_.create_subscription<msg::BaselineEstimate>(topic, role, [this, st](const msg::BaselineEstimate& m, const core::MessageInfo& i) {
          st->add(i.source_timestamp_ns, i.reception_timestamp_ns, msg::to_ns(m.header().stamp()), i.lost_before);
          estimate_ = core::from_pose_msg(m.pose_i1_i2().pose());
          FilterHealth h;
          h.stamp_ns = msg::to_ns(m.header().stamp());
          h.status = status_name(m.status());
          h.mode = m.mode();
          h.sources = source_names(m.sources());
          h.nis_vision = m.nis_vision();
          h.max_sigma_rot_deg = m.max_sigma_rot_rad() * 180.0 / M_PI;
          h.max_sigma_pos_mm = m.max_sigma_pos_m() * 1e3;
          h.imu_rejected = m.imu_rejected();
          h.vision_rejected = m.vision_rejected();
          h.resets = m.resets();
          health_ = h;
        });
      } else if (topic == prior_topic_ && t.type == "flexstereo_msgs/msg/BaselinePrior") {
        t.sub = ctx_.create_subscription<msg::BaselinePrior>(topic, role, [this, st](const msg::BaselinePrior& m, const core::MessageInfo& i) {
          st->add(i.source_timestamp_ns, i.reception_timestamp_ns, msg::to_ns(m.header().stamp()), i.lost_before);
          try {
            prior_ = core::from_prior_msg(m);
          } catch (const std::exception& e) {
            ctx_.log().warn("{}: unusable prior: {}", prior_topic_, e.what());
          }
        });
      } else if (topic == summary_topic_ && t.type == "flexstereo_msgs/msg/DepthSummary") {
        t.sub = ctx_.create_subscription<msg::DepthSummary>(topic, role, [this, st](const msg::DepthSummary& m, const core::MessageInfo& i) {
          st->add(i.source_timestamp_ns, i.reception_timestamp_ns, msg::to_ns(m.header().stamp()), i.lost_before,
                  m.frame_seq());
          Obstacle o;
          o.stamp_ns = msg::to_ns(m.header().stamp());
          o.valid = m.valid();
          o.nearest_depth_m = m.nearest_depth_m();
          o.azimuth_deg = m.nearest_bearing_azimuth_rad() * 180.0 / M_PI;
          o.elevation_deg = m.nearest_bearing_elevation_rad() * 180.0 / M_PI;
          o.median_depth_m = m.median_depth_m();
          o.valid_fraction = m.valid_fraction();
          o.frame_seq = m.frame_seq();
          obstacle_ = o;
        });
      } else if (topic == diagnostics_topic_ && t.type == "diagnostic_msgs/msg/DiagnosticArray") {
        t.sub = ctx_.create_subscription<msg::DiagnosticArray>(topic, role, [this, st](const msg::DiagnosticArray& m, const core::MessageInfo& i) {
          st->add(i.source_timestamp_ns, i.reception_timestamp_ns, msg::to_ns(m.header().stamp()), i.lost_before);
          for (const auto& s : m.status())
            diagnostics_[s.name()] = DiagnosticEntry{int(s.level()), s.message(), i.reception_timestamp_ns};
        });
      } else {
        const bool stamped = starts_with_header(t.type);
        t.sub = core::create_raw_subscription(ctx_, t.type, topic, role, [st, stamped](const uint8_t* d, std::size_t n, const core::MessageInfo& i) {
          st->add(i.source_timestamp_ns, i.reception_timestamp_ns, stamped ? header_stamp_ns(d, n) : std::nullopt,
                  i.lost_before);
        });
      }
      ctx_.log().debug("monitoring {} [{}] ({})", topic, role, t.type);
    } catch (const std::exception& e) {
      t.stats.reset();
      t.skipped = std::string("cannot subscribe: ") + e.what();
    }
  }

  void report() {
    discover();
    Snapshot s;
    s.now_ns = core::Context::now_ns();
    s.participants = ctx_.participant().topic_graph().participants();
    for (const auto& [name, t] : topics_)
      s.topics.push_back(TopicRow{name, t.type, t.writers, t.readers, t.reliable, t.transient_local, t.skipped, t.stats.get()});
    s.prior = prior_;
    s.estimate_T_i1_i2 = estimate_;
    s.health = health_;
    s.obstacle = obstacle_;
    s.diagnostics = diagnostics_;
    const bool last = reports_left_ == 1;
    if (!o_.once || last) {
      std::cout << (o_.json ? render_json(s) + "\n" : render_text(s, ansi_) + (ansi_ ? "" : "\n")) << std::flush;
    }
    if (reports_left_ > 0 && --reports_left_ == 0) core::request_shutdown(0);
  }

  MonitorOptions o_;
  std::string estimate_topic_, prior_topic_, summary_topic_, diagnostics_topic_;
  bool ansi_ = false;
  int64_t reports_left_ = -1;  // -1: until interrupted
  uint64_t graph_version_ = UINT64_MAX;
  std::map<std::string, TopicState> topics_;
  std::optional<BaselinePrior> prior_;
  std::optional<Pose> estimate_;
  std::optional<FilterHealth> health_;
  std::optional<Obstacle> obstacle_;
  std::map<std::string, DiagnosticEntry> diagnostics_;
};

}  // namespace

void register_monitor_components() {
  core::register_component<Monitor>("monitor", "lists topics with rates/latency/drops; baseline vs prior, filter health, obstacles");
}

}  // namespace flexstereo::monitor

// pipeline_trace: the end-to-end latency tracer (scripts/bench-pipeline.sh, scripts/soak.sh). Joins the
// domain like a ground station and matches every output to its input by stamp:
//   image -> depth:    depth/image publication time - stereo/pair publication time (same stamp)
//   IMU -> estimate:   baseline publication time - publication of the later IMU sample of that stamp
// and splits image -> depth by depth/summary's processing_ms (the stage's own work on that pair) from the
// rest: delivery to the stage, its queue, the wait for the estimate, publication.
// Publication times are the DDS source timestamps (same host, same clock): what a consumer of the
// topic sees, transport included. Writes one CSV row per matched output and prints p50/p90/p99/max.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"
#include "flexstereo/core/messages.hpp"

using namespace flexstereo;

namespace {

constexpr double kNoPipelineTimeoutS = 60.0;  // give up when nothing arrives at all

struct Series {
  std::vector<double> ms;
  void add(double v) { ms.push_back(v); }
  double pct(double p) const {
    if (ms.empty()) return NAN;
    std::vector<double> s = ms;
    const size_t k = std::min(s.size() - 1, static_cast<size_t>(p / 100.0 * (s.size() - 1) + 0.5));
    std::nth_element(s.begin(), s.begin() + k, s.end());
    return s[k];
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pipeline_trace: end-to-end latency of a running flexstereo pipeline (capture -> depth, -> estimate)"};
  std::string qos_file = std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/qos/flexstereo_qos.xml";
  std::string ns = "/flexstereo", csv_path, estimate_topic = "baseline";
  double duration_s = 0.0, idle_s = 10.0;
  app.add_option("--qos", qos_file, "QoS profiles file")->check(CLI::ExistingFile);
  app.add_option("--namespace", ns, "namespace of the pipeline's topics");
  app.add_option("--estimate-topic", estimate_topic, "BaselineEstimate topic (relative to the namespace)");
  app.add_option("--csv", csv_path, "write kind,stamp_ns,input_pub_ns,output_pub_ns,output_rx_ns,latency_ms rows here");
  app.add_option("--duration", duration_s, "stop after this many seconds (0: when idle)")->check(CLI::NonNegativeNumber);
  app.add_option("--idle", idle_s, "stop when no stereo pair arrived for this long after the first")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  core::install_signal_handling();

  auto qos = std::make_shared<core::QosLibrary>();
  qos->load(qos_file);
  core::ParticipantOptions po;
  po.name = "pipeline_trace";
  po.domain_id = core::domain_id_from_env();  // the launcher's rule: ROS_DOMAIN_ID, else 0
  auto participant = std::make_shared<core::Participant>(po, qos);
  core::Context ctx("pipeline_trace", ns, participant, ConfigNode());

  std::mutex m;
  std::unordered_map<int64_t, int64_t> pair_pub, imu_pub;  // stamp -> publication time
  Series depth_ms, estimate_ms;
  std::unordered_map<int64_t, double> depth_latency_ms, processing_ms;  // per stamp, joined at the end
  uint64_t pairs = 0, depths = 0, unmatched_depth = 0, estimates = 0, unmatched_est = 0;
  std::atomic<int64_t> last_pair_wall{0};
  int64_t first_pair_pub = 0, last_depth_pub = 0;
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    if (!csv) {
      std::fprintf(stderr, "pipeline_trace: cannot write %s\n", csv_path.c_str());
      return 1;
    }
    csv << "kind,stamp_ns,input_pub_ns,output_pub_ns,output_rx_ns,latency_ms\n";
  }
  auto row = [&](const char* kind, int64_t stamp, int64_t in, const core::MessageInfo& out) {
    const double ms = (out.source_timestamp_ns - in) * 1e-6;
    if (csv) csv << kind << ',' << stamp << ',' << in << ',' << out.source_timestamp_ns << ',' << out.reception_timestamp_ns
                 << ',' << ms << '\n';
    return ms;
  };

  auto pair_sub = ctx.create_subscription<msg::StereoImagePair>(
      "stereo/pair", "image_pair", [&](const msg::StereoImagePair& p, const core::MessageInfo& i) {
        std::lock_guard<std::mutex> lock(m);
        pair_pub[msg::to_ns(p.header().stamp())] = i.source_timestamp_ns;
        if (!pairs++) first_pair_pub = i.source_timestamp_ns;
        last_pair_wall = core::Context::now_ns();
      });
  auto depth_sub = ctx.create_subscription<msg::Image>(
      "depth/image", "image", [&](const msg::Image& d, const core::MessageInfo& i) {
        std::lock_guard<std::mutex> lock(m);
        const int64_t stamp = msg::to_ns(d.header().stamp());
        const auto it = pair_pub.find(stamp);
        if (it == pair_pub.end()) {
          ++unmatched_depth;
          return;
        }
        ++depths;
        last_depth_pub = i.source_timestamp_ns;
        const double ms = row("depth", stamp, it->second, i);
        depth_ms.add(ms);
        depth_latency_ms[stamp] = ms;
        pair_pub.erase(it);
      });
  auto summary_sub = ctx.create_subscription<msg::DepthSummary>(
      "depth/summary", "state", [&](const msg::DepthSummary& d, const core::MessageInfo&) {
        std::lock_guard<std::mutex> lock(m);
        processing_ms[msg::to_ns(d.header().stamp())] = d.processing_ms();
      });
  auto on_imu = [&](const msg::Imu& s, const core::MessageInfo& i) {
    std::lock_guard<std::mutex> lock(m);
    const int64_t stamp = msg::to_ns(s.header().stamp());
    int64_t& pub = imu_pub[stamp];
    pub = std::max(pub, i.source_timestamp_ns);  // the filter needs both rigs past the stamp
  };
  auto imu1_sub = ctx.create_subscription<msg::Imu>("imu1", "sensor", on_imu);
  auto imu2_sub = ctx.create_subscription<msg::Imu>("imu2", "sensor", on_imu);
  auto est_sub = ctx.create_subscription<msg::BaselineEstimate>(
      estimate_topic, "state", [&](const msg::BaselineEstimate& e, const core::MessageInfo& i) {
        std::lock_guard<std::mutex> lock(m);
        const int64_t stamp = msg::to_ns(e.header().stamp());
        const auto it = imu_pub.find(stamp);
        if (it == imu_pub.end()) {
          ++unmatched_est;
          return;
        }
        ++estimates;
        estimate_ms.add(row("estimate", stamp, it->second, i));
        // Stamps up to this one are done: forget them (bounded memory over a long soak).
        for (auto j = imu_pub.begin(); j != imu_pub.end();) j = j->first <= stamp ? imu_pub.erase(j) : std::next(j);
      });

  const int64_t start = core::Context::now_ns();
  while (!core::shutdown_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const int64_t now = core::Context::now_ns();
    if (duration_s > 0 && now - start > static_cast<int64_t>(duration_s * 1e9)) break;
    const int64_t lp = last_pair_wall.load();
    if (duration_s == 0 && lp && now - lp > static_cast<int64_t>(idle_s * 1e9)) break;
    if (!lp && now - start > static_cast<int64_t>(kNoPipelineTimeoutS * 1e9)) {
      std::fprintf(stderr, "pipeline_trace: no stereo pair within %.0f s (domain %d): is a pipeline running?\n",
                   kNoPipelineTimeoutS, po.domain_id);
      break;
    }
    std::lock_guard<std::mutex> lock(m);
    // Pairs whose depth never came (dropped or failed) would pile up: keep the last 10 s of stamps.
    for (auto j = pair_pub.begin(); j != pair_pub.end();)
      j = now - j->second > 10'000'000'000LL ? pair_pub.erase(j) : std::next(j);
    for (auto j = imu_pub.begin(); j != imu_pub.end();)
      j = now - j->second > 10'000'000'000LL ? imu_pub.erase(j) : std::next(j);
  }
  ctx.stop();
  std::lock_guard<std::mutex> lock(m);
  const double wall_s = (last_depth_pub - first_pair_pub) * 1e-9;
  std::printf("pairs %llu, depth maps %llu (unmatched %llu), estimates %llu (unmatched %llu)\n",
              (unsigned long long)pairs, (unsigned long long)depths, (unsigned long long)unmatched_depth,
              (unsigned long long)estimates, (unsigned long long)unmatched_est);
  std::printf("image->depth    ms: p50 %.2f  p90 %.2f  p99 %.2f  max %.2f\n", depth_ms.pct(50), depth_ms.pct(90),
              depth_ms.pct(99), depth_ms.pct(100));
  Series work, rest;
  for (const auto& [stamp, ms] : depth_latency_ms) {
    const auto p = processing_ms.find(stamp);
    if (p == processing_ms.end()) continue;
    work.add(p->second);
    rest.add(ms - p->second);
  }
  if (!work.ms.empty()) {
    std::printf("  of which the depth stage's work ms: p50 %.2f  p90 %.2f  p99 %.2f (%zu maps with a summary)\n",
                work.pct(50), work.pct(90), work.pct(99), work.ms.size());
    std::printf("  the rest (delivery, queue, estimate wait, publication) ms: p50 %.2f  p90 %.2f  p99 %.2f\n",
                rest.pct(50), rest.pct(90), rest.pct(99));
  }
  std::printf("imu->estimate   ms: p50 %.2f  p90 %.2f  p99 %.2f  max %.2f\n", estimate_ms.pct(50),
              estimate_ms.pct(90), estimate_ms.pct(99), estimate_ms.pct(100));
  if (wall_s > 0) std::printf("first pair -> last depth map: %.2f s wall\n", wall_s);
  return depths > 0 ? 0 : 1;
}

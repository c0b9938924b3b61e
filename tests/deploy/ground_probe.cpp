// deploy_ground_probe: what a ground station receives over the link, for scripts/test-deploy.sh.
// Subscribes to the telemetry topics with the bringup QoS (the same files and participant profile as
// bringup/ground.yaml), logs one CSV row per sample (topic, reception and source time, bytes) and prints
// a one-line JSON summary per topic at the end (/diagnostics: one row per status, bytes = level). A topic whose reader cannot be created (DDS-Security
// permissions deny it) is reported as "denied", not fatal.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"

namespace core = flexstereo::core;
namespace msg = flexstereo::msg;

namespace {

std::atomic<bool> g_stop{false};

struct Stats {
  uint64_t count = 0;
  uint64_t bytes = 0;
  bool denied = false;
};

class Probe {
 public:
  Probe(core::Context& ctx, const std::string& csv) : ctx_(ctx), csv_(csv) {
    if (!csv_) throw std::runtime_error(csv + ": cannot write");
  }

  template <class T>
  void add(const std::string& key, const std::string& topic, const std::string& role) {
    try {
      subs_.push_back(ctx_.create_subscription<T>(topic, role, [this, key](const T& m, const core::MessageInfo& i) {
        record(key, i, payload_bytes(m));
      }));
      stats_[key];
    } catch (const std::exception& e) {
      std::cerr << "ground_probe: no reader for " << topic << ": " << e.what() << "\n";
      stats_[key].denied = true;
    }
  }

  /// /diagnostics: one row per status, keyed `diag:<status name>` (which component is alive and how).
  void add_diagnostics() {
    subs_.push_back(ctx_.create_subscription<msg::DiagnosticArray>(
        "/diagnostics", "state", [this](const msg::DiagnosticArray& m, const core::MessageInfo& i) {
          for (const auto& st : m.status()) record("diag:" + st.name(), i, st.level());
        }));
  }

  void summary() {
    std::lock_guard<std::mutex> lock(m_);
    csv_.flush();
    for (const auto& [key, s] : stats_) {
      std::printf("{\"topic\": \"%s\", \"count\": %llu, \"bytes\": %llu, \"denied\": %s}\n", key.c_str(),
                  static_cast<unsigned long long>(s.count), static_cast<unsigned long long>(s.bytes),
                  s.denied ? "true" : "false");
    }
    std::fflush(stdout);
  }

 private:
  template <class T>
  static size_t payload_bytes(const T&) { return sizeof(T); }
  static size_t payload_bytes(const msg::CompressedImage& m) { return m.data().size(); }
  static size_t payload_bytes(const msg::StereoImagePair& m) { return m.left().data().size() + m.right().data().size(); }

  void record(const std::string& key, const core::MessageInfo& info, size_t bytes) {
    std::lock_guard<std::mutex> lock(m_);
    auto& s = stats_[key];
    ++s.count;
    s.bytes += bytes;
    csv_ << key << ',' << info.reception_timestamp_ns << ',' << info.source_timestamp_ns << ',' << bytes << '\n';
  }

  core::Context& ctx_;
  std::ofstream csv_;
  std::mutex m_;
  std::map<std::string, Stats> stats_;
  std::vector<std::unique_ptr<core::SubscriptionBase>> subs_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Ground-side probe for the deployment tests: records what arrives over the link."};
  std::vector<std::string> qos_files;
  std::string profile, csv, ns = "/flexstereo";
  std::vector<std::string> topics{"baseline", "summary", "preview", "prior"};
  double duration_s = 10.0;
  app.add_option("--qos", qos_files, "QoS XML files, loaded in order (bringup/qos/...)")->required();
  app.add_option("--participant", profile, "participant profile (e.g. flexstereo_ground)")->required();
  app.add_option("--duration", duration_s, "seconds to listen (SIGINT/SIGTERM stop earlier)")->check(CLI::Range(0.1, 3600.0));
  app.add_option("--out", csv, "CSV file: topic,reception_ns,source_ns,bytes per sample")->required();
  app.add_option("--namespace", ns, "ROS namespace of the topics");
  app.add_option("--topics", topics, "of: baseline summary preview prior pair diagnostics")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  try {
    auto qos = std::make_shared<core::QosLibrary>();
    for (const auto& f : qos_files) qos->load(f);
    core::ParticipantOptions po;
    po.name = "ground_probe";
    po.participant_profile = profile;
    po.domain_id = core::domain_id_from_env();
    auto participant = std::make_shared<core::Participant>(po, qos);
    core::Context ctx("ground_probe", ns, participant, flexstereo::ConfigNode());
    Probe probe(ctx, csv);
    for (const auto& t : topics) {
      if (t == "baseline") probe.add<msg::BaselineEstimate>(t, "baseline", "telemetry_state");
      else if (t == "summary") probe.add<msg::DepthSummary>(t, "depth/summary", "telemetry_state");
      else if (t == "preview") probe.add<msg::CompressedImage>(t, "depth/preview/compressed", "telemetry_preview");
      else if (t == "prior") probe.add<msg::BaselinePrior>(t, "prior", "latched");
      else if (t == "diagnostics") probe.add_diagnostics();
      else if (t == "pair") probe.add<msg::StereoImagePair>(t, "stereo/pair", "image_pair");
      else throw std::invalid_argument("--topics: unknown topic '" + t + "'");
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
    while (!g_stop && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    probe.summary();
  } catch (const std::exception& e) {
    std::cerr << "ground_probe: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

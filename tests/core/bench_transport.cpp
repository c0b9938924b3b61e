// Image-pair transport between two processes: p50/p99 latency and throughput per QoS configuration.
//   bench_transport [--pairs N] [--rate HZ]       (prints a table; docs/performance.md records it)
// The parent publishes 720x480x2 mono8 StereoImagePairs; a child process (this binary, --subscriber)
// takes them and reports source->reception latency (same host clock) and losses.
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/convert.hpp"
#include "flexstereo/core/messages.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {

struct Config {
  const char* name;
  const char* participant_profile;  // "" = Fast DDS defaults (builtin transports)
  const char* role;
};

const Config kConfigs[] = {
    {"image_pair, SHM 8 MiB (flexstereo default)", "flexstereo_participant", "image_pair"},
    {"image_pair, UDP 4 MiB buffers (two-host path)", "flexstereo_participant_udp", "image_pair"},
    {"Fast DDS default transports (512 KiB SHM)", "", "image_pair"},
};

std::shared_ptr<core::Participant> make_participant(const Config& c, int domain) {
  auto qos = std::make_shared<core::QosLibrary>();
  qos->load(std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/qos/flexstereo_qos.xml");
  core::ParticipantOptions po;
  po.domain_id = domain;
  po.name = "bench_transport";
  po.participant_profile = c.participant_profile;
  po.fastdds_defaults = !*c.participant_profile;
  return std::make_shared<core::Participant>(po, qos);
}

int subscriber(int config, int domain, int pairs, const std::string& out) {
  auto p = make_participant(kConfigs[config], domain);
  core::Context ctx("bench_sub", "/bench", p, ConfigNode());
  std::vector<double> lat_ms;
  std::atomic<int> got{0};
  auto sub = ctx.create_subscription<msg::StereoImagePair>(
      "pair", kConfigs[config].role, [&](const msg::StereoImagePair& m, const core::MessageInfo& i) {
        lat_ms.push_back((i.reception_timestamp_ns - i.source_timestamp_ns) * 1e-6);
        if (m.left().data().size() != 720u * 480u) std::abort();
        ++got;
      });
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (got < pairs && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  std::this_thread::sleep_for(200ms);
  ctx.stop();
  std::ofstream f(out);
  for (double v : lat_ms) f << v << "\n";
  return 0;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Image-pair transport benchmark between two processes (p50/p99 latency, throughput)"};
  int pairs = 400, config = -1, domain = 90 + ::getpid() % 40;
  double rate = 20.0;
  std::string out;
  bool as_subscriber = false;
  app.add_option("--pairs", pairs, "pairs per configuration")->capture_default_str();
  app.add_option("--rate", rate, "publish rate [Hz]; 0 = as fast as possible")->capture_default_str();
  app.add_flag("--subscriber", as_subscriber, "(internal) run the subscriber side");
  app.add_option("--config", config, "(internal)");
  app.add_option("--domain", domain, "(internal)");
  app.add_option("--out", out, "(internal)");
  CLI11_PARSE(app, argc, argv);
  if (as_subscriber) return subscriber(config, domain, pairs, out);

  cv::Mat img(480, 720, CV_8UC1);
  cv::randu(img, 0, 255);
  std::printf("%-48s %9s %9s %9s %8s %12s\n", "configuration", "p50 [ms]", "p99 [ms]", "max [ms]", "lost", "MB/s");
  for (int c = 0; c < static_cast<int>(std::size(kConfigs)); ++c) {
    const std::string lat_file = "/tmp/bench_transport_" + std::to_string(::getpid()) + "_" + std::to_string(c);
    const pid_t child = fork();
    if (child == 0) {
      execl(argv[0], argv[0], "--subscriber", "--config", std::to_string(c).c_str(), "--domain",
            std::to_string(domain + c).c_str(), "--pairs", std::to_string(pairs).c_str(), "--out", lat_file.c_str(),
            nullptr);
      _exit(127);
    }
    {
      auto p = make_participant(kConfigs[c], domain + c);
      core::Context ctx("bench_pub", "/bench", p, ConfigNode());
      auto pub = ctx.create_publisher<msg::StereoImagePair>("pair", kConfigs[c].role);
      if (!pub->wait_for_matched(1, 20s)) {
        std::printf("%-48s no match\n", kConfigs[c].name);
        continue;
      }
      std::this_thread::sleep_for(500ms);
      msg::StereoImagePair m;
      m.left(core::to_image_msg(img, 0, "c1"));
      m.right(core::to_image_msg(img, 0, "c2"));
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < pairs; ++i) {
        m.header().stamp(msg::to_time(i));
        pub->publish(m);
        if (rate > 0) std::this_thread::sleep_until(t0 + std::chrono::duration<double>((i + 1) / rate));
      }
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      int status = 0;
      waitpid(child, &status, 0);
      std::vector<double> lat;
      std::ifstream f(lat_file);
      for (double v; f >> v;) lat.push_back(v);
      std::remove(lat_file.c_str());
      const double mb = 2.0 * 720 * 480 * lat.size() / 1e6 / secs;
      std::printf("%-48s %9.3f %9.3f %9.3f %8d %12.1f\n", kConfigs[c].name, percentile(lat, 0.5), percentile(lat, 0.99),
                  percentile(lat, 1.0), pairs - static_cast<int>(lat.size()), mb);
      std::fflush(stdout);
    }
  }
  return 0;
}

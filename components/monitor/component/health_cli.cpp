// `flexstereo health`: listens on /diagnostics and exits 0 once every required component reports OK
// or WARN, 1 when the window ends first (a component silent, ERROR or STALE). The container images'
// HEALTHCHECK (docker/healthcheck.sh); the verdict is flexstereo_monitor's evaluate_health().
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"
#include "flexstereo/core/qos.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/monitor/components.hpp"
#include "flexstereo/monitor/health.hpp"

namespace flexstereo::monitor {

namespace {

struct HealthArgs {
  std::vector<std::string> qos;  // empty: core::default_qos_file()
  std::string profile;
  double duration_s = 10.0;
  HealthOptions health;
};

bool check_health(const HealthArgs& a) {
  core::install_signal_handling();
  auto qos = std::make_shared<core::QosLibrary>();
  for (const auto& f : a.qos.empty() ? std::vector<std::string>{core::default_qos_file()} : a.qos) qos->load(f);
  core::ParticipantOptions po;
  po.name = "flexstereo_health";
  po.participant_profile = a.profile;
  po.domain_id = core::domain_id_from_env();
  auto participant = std::make_shared<core::Participant>(po, qos);
  core::Context ctx("health", "/", participant, ConfigNode());
  std::mutex m;
  std::map<std::string, DiagnosticEntry> latest;
  auto sub = ctx.create_subscription<msg::DiagnosticArray>(
      "/diagnostics", "state", [&](const msg::DiagnosticArray& d, const core::MessageInfo& i) {
        std::lock_guard<std::mutex> lock(m);
        for (const auto& s : d.status()) latest[s.name()] = DiagnosticEntry{int(s.level()), s.message(), i.reception_timestamp_ns};
      });
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.duration_s);
  HealthVerdict v;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(m);
      v = evaluate_health(latest, a.health);
    }
    if (v.healthy || core::shutdown_requested() || std::chrono::steady_clock::now() >= end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  sub.reset();
  for (const auto& l : v.lines) std::cout << l << "\n";
  std::cout << (v.healthy ? "healthy" : "unhealthy") << std::endl;
  return v.healthy;
}

}  // namespace

void add_health_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("health", "Exit 0 when the given components report OK or WARN on /diagnostics "
                                           "within the window, else 1 (container healthcheck)");
  auto a = std::make_shared<HealthArgs>();
  cmd->add_option("--qos", a->qos, "QoS profile files, loaded in order (those of the launch file; default: "
                                   "the shipped bringup/qos/flexstereo_qos.xml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--participant", a->profile, "participant profile (the launch's, e.g. flexstereo_link_secure)");
  cmd->add_option("--require", a->health.required, "status names that must report, e.g. /flexstereo/depth "
                                                   "(default: every status heard, at least one)")->delimiter(',');
  cmd->add_option("--max-level", a->health.max_level, "worst level still healthy: 0 OK, 1 WARN, 2 ERROR")
      ->check(CLI::Range(0, 2))->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "longest time to listen [s]")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
  cmd->callback([a] {
    if (!check_health(*a)) std::exit(1);  // after the participant is gone
  });
}

}  // namespace flexstereo::monitor

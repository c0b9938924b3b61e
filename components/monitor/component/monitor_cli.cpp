// `flexstereo monitor`: runs one monitor component in its own participant (a ground station's view of
// the domain; over the network with --profile flexstereo_participant_udp or ROS_DISCOVERY_SERVER).
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "flexstereo/core/launch.hpp"
#include "flexstereo/core/qos.hpp"
#include "flexstereo/monitor/components.hpp"

namespace flexstereo::monitor {

namespace {

/// With ROS_DISCOVERY_SERVER set, Fast DDS makes every participant a discovery CLIENT, and a client only
/// learns the endpoints of topics it has endpoints on itself. The monitor must see every topic, so it joins
/// as a SUPER_CLIENT (what ROS 2 introspection tools need too): a participant profile written from the
/// variable ("ip:port;ip:port", position = server id; Fast DDS 2.9 has no ROS_SUPER_CLIENT variable).
/// Returns the overlay file, or "" when the variable is unset.
std::string super_client_overlay(const std::string& profile_name) {
  const char* env = std::getenv("ROS_DISCOVERY_SERVER");
  if (!env || !*env) return "";
  std::ostringstream servers;
  std::stringstream list(env);
  std::string entry;
  for (int id = 0; std::getline(list, entry, ';'); ++id) {
    if (entry.empty()) continue;
    const auto colon = entry.rfind(':');
    const std::string ip = colon == std::string::npos ? entry : entry.substr(0, colon);
    const std::string port = colon == std::string::npos ? "11811" : entry.substr(colon + 1);
    if (ip.empty() || port.empty() || port.find_first_not_of("0123456789") != std::string::npos || id > 255)
      throw std::invalid_argument("ROS_DISCOVERY_SERVER entry '" + entry + "' is not IP[:PORT]");
    char prefix[64];  // the GUID prefix `fastdds discovery -i ID` uses
    std::snprintf(prefix, sizeof prefix, "44.53.%02x.5f.45.50.52.4f.53.49.4d.41", id);
    servers << "<RemoteServer prefix=\"" << prefix << "\"><metatrafficUnicastLocatorList><locator><udpv4><address>"
            << ip << "</address><port>" << port << "</port></udpv4></locator></metatrafficUnicastLocatorList></RemoteServer>";
  }
  const std::string path = "/tmp/flexstereo_monitor_" + std::to_string(::getpid()) + ".xml";
  std::ofstream(path) << "<?xml version=\"1.0\"?><dds><profiles xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">"
                      << "<participant profile_name=\"" << profile_name << "\"><rtps><builtin><discovery_config>"
                      << "<discoveryProtocol>SUPER_CLIENT</discoveryProtocol><discoveryServersList>" << servers.str()
                      << "</discoveryServersList></discovery_config></builtin><userTransports>"
                      << "<transport_id>flexstereo_udp</transport_id></userTransports>"
                      << "<useBuiltinTransports>false</useBuiltinTransports></rtps></participant></profiles></dds>\n";
  return path;
}

}  // namespace

void add_monitor_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("monitor", "Live view of a running flexstereo: topics with rates, latency and "
                                            "drops, baseline vs prior, filter health, obstacles, diagnostics");
  struct Args {
    std::string ns = "/flexstereo", qos, profile;  // qos empty: core::default_qos_file()
    double period = 1.0, duration = 0.0;
    bool once = false, json = false, all = false;
    int domain = -1;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--namespace", a->ns, "namespace of the pipeline's topics (baseline, prior, depth/summary)")
      ->capture_default_str();
  cmd->add_option("--period", a->period, "report period [s]")->check(CLI::Range(0.05, 3600.0))->capture_default_str();
  cmd->add_option("--duration", a->duration, "exit after this long [s] (0: until Ctrl-C)")->check(CLI::Range(0.0, 1e7));
  cmd->add_flag("--once", a->once, "print a single report (after --duration, else after one period) and exit");
  cmd->add_flag("--json", a->json, "one JSON object per report and line (for scripts)");
  cmd->add_flag("--all", a->all, "also subscribe image pairs, raw images and point clouds (not over a thin link)");
  cmd->add_option("--domain", a->domain, "DDS domain (default: ROS_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  cmd->add_option("--qos", a->qos, "QoS profile file (default: the shipped bringup/qos/flexstereo_qos.xml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--profile", a->profile, "participant profile, e.g. flexstereo_participant_udp (default with "
                                           "ROS_DISCOVERY_SERVER set: a SUPER_CLIENT of those servers, over UDP)");
  cmd->callback([a] {
    // stdout carries only the reports (scripts parse --json): the runtime's own log lines go to stderr.
    auto log = spdlog::stderr_color_mt("monitor_cli");
    log->set_level(spdlog::default_logger()->level());
    spdlog::set_default_logger(log);
    if (a->domain >= 0) ::setenv("ROS_DOMAIN_ID", std::to_string(a->domain).c_str(), 1);
    YAML::Node p;
    p["period_s"] = a->period;
    p["duration_s"] = a->duration;
    p["once"] = a->once;
    p["json"] = a->json;
    p["all"] = a->all;
    core::LaunchSpec spec;
    spec.qos_file = a->qos.empty() ? core::default_qos_file() : a->qos;
    spec.participant_profile = a->profile;
    spec.ns = a->ns;
    const std::string overlay = a->profile.empty() ? super_client_overlay("flexstereo_monitor_super_client") : "";
    if (!overlay.empty()) {  // UDP transport of the QoS file, discovery through the servers
      spec.qos_overlays.push_back(overlay);
      spec.participant_profile = "flexstereo_monitor_super_client";
    }
    const core::ComponentSpec monitor{"monitor", "monitor", ConfigNode::from_node(p, "flexstereo monitor")};
    int code = 0;
    try {
      code = core::run_process(spec, {&monitor}, "flexstereo_monitor");
    } catch (...) {
      if (!overlay.empty()) std::remove(overlay.c_str());
      throw;
    }
    if (!overlay.empty()) std::remove(overlay.c_str());
    if (code != 0) std::exit(code);
  });
}

}  // namespace flexstereo::monitor

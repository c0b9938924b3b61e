// `flexstereo mcap play FILE`: runs one mcap_player component in this process (it needs the DDS runtime,
// so it lives here, not in the DDS-free flexstereo_record library).
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <filesystem>

#include "flexstereo/core/launch.hpp"
#include "flexstereo/core/qos.hpp"
#include "flexstereo/record/components.hpp"

namespace flexstereo::record {

void add_mcap_play_command(CLI::App& app) {
  CLI::App* mcap = app.get_subcommand("mcap");
  auto* play = mcap->add_subcommand("play", "Replay an MCAP recording onto DDS (ROS types, recorded QoS)");
  struct Args {
    std::string file, qos, profile;  // qos empty: core::default_qos_file()
    std::vector<std::string> topics;
    double rate = 1.0;
    bool loop = false, start_paused = false;
    int domain = -1, min_subscribers = 0;
  };
  auto a = std::make_shared<Args>();
  play->add_option("file", a->file, "MCAP file (a recording cut short plays up to its last complete chunk)")
      ->required()->check(CLI::ExistingFile);
  play->add_option("--rate", a->rate, "speed factor; 0 = as fast as reliable readers acknowledge")
      ->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  play->add_option("--topics", a->topics, "recorded topics to replay (default: all)")->delimiter(',');
  play->add_flag("--loop", a->loop, "start over after the last message, until interrupted");
  play->add_flag("--start-paused", a->start_paused, "wait for Enter before playing (Enter toggles pause)");
  play->add_option("--min-subscribers", a->min_subscribers, "wait until a replayed topic has this many readers")
      ->check(CLI::Range(0, 64));
  play->add_option("--domain", a->domain, "DDS domain (default: ROS_DOMAIN_ID, else 0)")->check(CLI::Range(0, 232));
  play->add_option("--qos", a->qos, "QoS profile file (default: the shipped bringup/qos/flexstereo_qos.xml)")
      ->check(CLI::ExistingFile);
  play->add_option("--profile", a->profile, "participant profile, e.g. flexstereo_participant_udp");
  play->callback([a] {
    if (a->domain >= 0) ::setenv("ROS_DOMAIN_ID", std::to_string(a->domain).c_str(), 1);
    YAML::Node p;
    p["file"] = std::filesystem::absolute(a->file).string();
    p["rate"] = a->rate;
    p["loop"] = a->loop;
    p["start_paused"] = a->start_paused;
    p["min_subscribers"] = a->min_subscribers;
    for (const auto& t : a->topics) p["topics"].push_back(t);
    core::LaunchSpec spec;
    spec.qos_file = a->qos.empty() ? core::default_qos_file() : a->qos;
    spec.participant_profile = a->profile;
    const core::ComponentSpec player{"mcap_player", "mcap_player", ConfigNode::from_node(p, "flexstereo mcap play")};
    const int code = core::run_process(spec, {&player}, "mcap_play");
    if (code != 0) std::exit(code);
  });
}

}  // namespace flexstereo::record

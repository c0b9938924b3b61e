// The one place that lists the stages linked into `flexstereo`: their subcommands and components.
#include "flexstereo/calib/cli.hpp"
#include "flexstereo/cli/commands.hpp"
#include "flexstereo/depth/cli.hpp"
#include "flexstereo/record/cli.hpp"
#include "flexstereo/sim/cli.hpp"
#include "flexstereo/vision/cli.hpp"
#include "flexstereo/bridge/components.hpp"
#include "flexstereo/calib/components.hpp"
#include "flexstereo/depth/components.hpp"
#include "flexstereo/eval/components.hpp"
#include "flexstereo/filter/components.hpp"
#include "flexstereo/monitor/components.hpp"
#include "flexstereo/record/components.hpp"
#include "flexstereo/sim/components.hpp"
#include "flexstereo/sync/components.hpp"
#include "flexstereo/vision/components.hpp"

namespace flexstereo::cli {

void register_all_components() {
  sim::register_player_component();
  sim::register_live_sim_component();
  vision::register_vision_components();
  filter::register_filter_components();
  depth::register_depth_components();
  calib::register_calib_components();
  record::register_record_components();
  bridge::register_bridge_components();
  monitor::register_monitor_components();
  sync::register_sync_components();
}

void add_stage_commands(CLI::App& app) {
  sim::add_sim_command(app);
  calib::add_calib_command(app);
  vision::add_vision_command(app);
  depth::add_depth_middlebury_command(app);
  depth::add_realdata_command(app);
  eval::add_eval_command(app);
  record::add_mcap_command(app);
  record::add_mcap_play_command(app);
  monitor::add_monitor_command(app);
  monitor::add_health_command(app);
}

}  // namespace flexstereo::cli

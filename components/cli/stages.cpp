// The one place that lists the stages linked into `flexstereo`: their subcommands and components.
#include "flexstereo/calib/cli.hpp"
#include "flexstereo/cli/commands.hpp"
#include "flexstereo/depth/cli.hpp"
#include "flexstereo/record/cli.hpp"
#include "flexstereo/sim/cli.hpp"
#include "flexstereo/vision/cli.hpp"

namespace flexstereo {
namespace sim {
void register_player_component();
void register_live_sim_component();
}  // namespace sim
namespace vision {
void register_vision_components();
}
namespace filter {
void register_filter_components();
}
namespace depth {
void register_depth_components();
}
namespace calib {
void register_calib_components();
}
namespace eval {
void add_eval_command(CLI::App& app);  // --mcap decodes DDS samples: in flexstereo_eval_components
}
namespace record {
void register_record_components();
void add_mcap_play_command(CLI::App& app);  // needs the DDS runtime: in flexstereo_record_components
}
namespace bridge {
void register_bridge_components();
}
namespace monitor {
void register_monitor_components();
void add_monitor_command(CLI::App& app);
}
namespace sync {
void register_sync_components();
}

namespace cli {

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
}

}  // namespace cli
}  // namespace flexstereo

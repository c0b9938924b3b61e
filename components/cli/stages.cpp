// The one place that lists the stages linked into `flexstereo`.
#include "flexstereo/cli/commands.hpp"

namespace flexstereo::cli {

void register_all_components() {}

void add_stage_commands(CLI::App& app) { (void)app; }

}  // namespace flexstereo::cli

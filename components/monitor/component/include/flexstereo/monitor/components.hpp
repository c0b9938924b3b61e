#pragma once
// What the monitor components library gives the `flexstereo` executable (components/cli/stages.cpp).
namespace CLI { class App; }

namespace flexstereo::monitor {

void register_monitor_components();  // monitor
/// `flexstereo monitor`.
void add_monitor_command(CLI::App& app);
/// `flexstereo health`.
void add_health_command(CLI::App& app);

}  // namespace flexstereo::monitor

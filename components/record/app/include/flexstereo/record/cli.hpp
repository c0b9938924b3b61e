#pragma once
#include <CLI/CLI.hpp>

namespace flexstereo::record {
/// `flexstereo mcap info FILE`: profile, whether the file is complete, chunks, time span, and per channel
/// its topic, schema, encoding and message count (a file cut short is recovered and says so).
void add_mcap_command(CLI::App& app);
}  // namespace flexstereo::record

#pragma once
// What the record components library gives the `flexstereo` executable (components/cli/stages.cpp).
namespace CLI { class App; }

namespace flexstereo::record {

void register_record_components();  // mcap_recorder, mcap_player
void register_player_component();   // mcap_player (registered by register_record_components)
/// `flexstereo mcap play`: needs the DDS runtime.
void add_mcap_play_command(CLI::App& app);

}  // namespace flexstereo::record

#pragma once
// What the sim components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::sim {

void register_player_component();  // dataset_player: replays a dataset
void register_live_sim_component();  // live_sim: renders the flight as it flies

}  // namespace flexstereo::sim

#pragma once
// What the bridge components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::bridge {

void register_bridge_components();  // foxglove_bridge

}  // namespace flexstereo::bridge

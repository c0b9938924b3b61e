#pragma once
// What the depth components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::depth {

void register_depth_components();  // stereo_depth

}  // namespace flexstereo::depth

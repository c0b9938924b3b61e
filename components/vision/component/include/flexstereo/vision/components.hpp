#pragma once
// What the vision components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::vision {

void register_vision_components();  // vision_pose

}  // namespace flexstereo::vision

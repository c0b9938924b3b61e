#pragma once
// What the calib components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::calib {

void register_calib_components();  // prior_publisher

}  // namespace flexstereo::calib

#pragma once
// What the filter components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::filter {

void register_filter_components();  // baseline_filter

}  // namespace flexstereo::filter

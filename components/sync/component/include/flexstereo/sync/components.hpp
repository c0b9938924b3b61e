#pragma once
// What the sync components library gives the `flexstereo` executable (components/cli/stages.cpp).

namespace flexstereo::sync {

void register_sync_components();  // stereo_sync

}  // namespace flexstereo::sync

#pragma once
// What the eval components library gives the `flexstereo` executable (components/cli/stages.cpp).
namespace CLI { class App; }

namespace flexstereo::eval {

/// `flexstereo eval`: in the components library because --mcap decodes DDS samples.
void add_eval_command(CLI::App& app);

}  // namespace flexstereo::eval

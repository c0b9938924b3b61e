// Stand-alone driver of the eval and depth-middlebury subcommands (for development and CI runs before
// the `flexstereo` executable links them): `eval_tool eval --out DIR ...`, `eval_tool depth-middlebury`.
#include <cstdio>
#include <exception>

#include "flexstereo/depth/cli.hpp"
#include "flexstereo/eval/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"flexstereo evaluation tools"};
  app.require_subcommand(1);
  flexstereo::eval::add_eval_command(app);
  flexstereo::depth::add_depth_middlebury_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

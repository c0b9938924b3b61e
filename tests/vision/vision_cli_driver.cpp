// Stand-alone driver of `flexstereo vision` for evaluation runs without the product CLI.
#include <cstdio>

#include "flexstereo/vision/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app("flexstereo vision driver");
  flexstereo::vision::add_vision_command(app);
  app.require_subcommand(1);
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

// Stand-alone driver of `flexstereo sim` for this stage's benchmarks (the product CLI is components/cli).
#include <cstdio>

#include "flexstereo/sim/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app("flexstereo sim driver");
  flexstereo::sim::add_sim_command(app);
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

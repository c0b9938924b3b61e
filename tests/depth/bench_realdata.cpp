// `bench_realdata realdata --out DIR [...]`: the `flexstereo realdata` command linked without the DDS
// stages (same code: depth::add_realdata_command), for quick parameter studies on the shared real data.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "flexstereo/depth/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app("flexstereo realdata without the rest of the CLI");
  app.require_subcommand(1);
  flexstereo::depth::add_realdata_command(app);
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

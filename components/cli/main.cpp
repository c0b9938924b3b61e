// `flexstereo`: the one command line. Subcommands run stages offline (sim, calib, eval, ...) or start
// DDS components (launch, run). Every error ends in a message naming the input and a non-zero exit.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <iostream>

#include "flexstereo/cli/commands.hpp"
#include "flexstereo/common/data_dir.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/launch.hpp"

using namespace flexstereo;

namespace {

std::string self_exe(const char* argv0) {
  const std::string p = executable_path();
  return p.empty() ? std::string(argv0) : p;
}

void add_launch_commands(CLI::App& app, const std::string& exe) {
  auto* launch = app.add_subcommand("launch", "Start the components a bringup YAML describes, grouped into processes");
  static std::string file, process;
  static bool single = false;
  static int participant_id = -1;
  static std::vector<std::string> arg_list;
  launch->add_option("file", file, "launch file, e.g. bringup/single_host.yaml")->required()->check(CLI::ExistingFile);
  launch->add_option("--process", process, "run only this process of the file (used by the launcher itself)");
  launch->add_option("--participant-id", participant_id,
                     "DDS participant id of this process (the launcher gives each process incarnation its own)")
      ->check(CLI::Range(-1, core::kLaunchParticipantIds - 1));
  launch->add_flag("--single-process", single, "run every component of the file in this one process");
  launch->add_option("--arg", arg_list, "NAME=VALUE substituted for ${NAME} in the file (repeatable)");
  launch->callback([exe] {
    std::map<std::string, std::string> args;
    for (const auto& a : arg_list) {
      const auto eq = a.find('=');
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--arg '" + a + "' is not NAME=VALUE");
      args[a.substr(0, eq)] = a.substr(eq + 1);
    }
    const core::LaunchSpec spec = core::LaunchSpec::load(file, args);
    if (!process.empty()) {
      std::vector<const core::ComponentSpec*> comps;
      for (const auto& c : spec.process(process).components) comps.push_back(&c);
      throw cli::ExitCode{core::run_process(spec, comps, process, participant_id)};
    }
    throw cli::ExitCode{core::launch(spec, single, exe)};
  });

  auto* list = app.add_subcommand("components", "List the component types this build can start");
  list->callback([] {
    for (const auto& [type, desc] : core::ComponentRegistry::instance().list()) {
      std::cout << "  " << type << std::string(type.size() < 22 ? 22 - type.size() : 1, ' ') << desc << "\n";
    }
  });
}

}  // namespace

int main(int argc, char** argv) {
  // Every log line goes to stderr: stdout carries results (JSON, tables) that callers parse.
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("", std::make_shared<spdlog::sinks::stderr_color_sink_mt>()));
  // SIGINT/SIGTERM keep their default action (stop now, non-zero exit) in the offline commands; the
  // component runtime (launch, run_process) turns them into an orderly shutdown.
  cli::register_all_components();
  CLI::App app{"flexstereo: baseline estimation and depth for flexible wide-baseline stereo on fixed-wing UAVs"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Show help of every subcommand");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  app.parse_complete_callback([&] { spdlog::set_level(spdlog::level::from_str(log_level)); });
  add_launch_commands(app, self_exe(argv[0]));
  cli::add_stage_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cli::ExitCode& e) {
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "flexstereo: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}

#pragma once
// `flexstereo launch bringup/<name>.yaml`: a launch file lists processes, each a set of components with
// their parameters, plus the QoS profile file and topic-role overrides. Every problem (unknown key,
// missing file, unknown component type, bad parameter) fails at start naming file and key.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "flexstereo/common/config.hpp"

namespace flexstereo::core {

struct ComponentSpec {
  std::string type;
  std::string name;
  ConfigNode params;  // the component's parameters (inline or from params_file)
  // `nice` (0..19, default 0): the nice value of this component's executor thread, where its callbacks
  // run. Only lowers the priority (no privilege needed): a stage whose output is applied late anyway
  // (vision_pose: the filter replays a late measurement) yields the cores to a latency-critical one.
  int nice = 0;
};

struct ProcessSpec {
  std::string name;
  bool respawn = false;  // restart the process when it dies (not when it exits cleanly)
  double respawn_delay_s = 0.5;
  // `compute_threads`: OpenCV's worker threads in this process (0: OpenCV's default, one per core; 1:
  // each algorithm in its caller's thread). Measured trade-off in docs/runtime.md.
  int compute_threads = 0;
  // `retain_memory` (default true): freed memory stays in the process (glibc: no trimming, no mmap for
  // blocks under 32 MB), so a buffer released and allocated again, or a stage's start-up warm-up and
  // the stage itself, reuse pages already touched instead of faulting fresh ones in flight. The
  // resident size then stays at its peak. docs/runtime.md.
  bool retain_memory = true;
  std::vector<ComponentSpec> components;
};

struct LaunchSpec {
  std::string file;
  std::string qos_file;
  // `qos_overlays: [files]`: more profile files loaded after qos_file (extra roles, participant
  // profiles such as the radio link or DDS-Security identities; names must not repeat).
  std::vector<std::string> qos_overlays;
  std::string participant_profile;
  std::string ns = "/flexstereo";
  int domain_id = 0;  // ROS_DOMAIN_ID, when set, overrides
  std::map<std::string, std::string> topic_roles;
  // `start_interval_s`: processes start this far apart, in file order. Fast DDS 2.9.1's security
  // plugin can lose a handshake when one participant discovers two new secure participants at once
  // (docs/deployment.md); staggered starts keep them apart. Respawns are single joins already.
  double start_interval_s = 0.0;
  // `use_sim_time`: every component's default for its own `use_sim_time` parameter (ROS 2 launch's
  // global use_sim_time): their stamps follow /clock (Context::ros_now_ns()).
  bool use_sim_time = false;
  std::vector<ProcessSpec> processes;
  ConfigNode root;

  /// `args` substitute `${name}` in the file text (then the environment does; an unknown name fails).
  static LaunchSpec load(const std::string& path, const std::map<std::string, std::string>& args = {});
  std::map<std::string, std::string> args;  // as given, passed on to child processes
  const ProcessSpec& process(const std::string& name) const;
};

/// Runs the components of one process until shutdown is requested (signal or a component asking).
/// Returns the process exit code. `participant_id` >= 0 numbers its DDS participant (see launch()).
int run_process(const LaunchSpec& spec, const std::vector<const ComponentSpec*>& components,
                const std::string& process_name, int participant_id = -1);

/// Runs a whole launch file: each process as a child (`<self> launch FILE --process NAME
/// --participant-id N`), or all components in this process when `single_process`. Forwards
/// SIGINT/SIGTERM, stops the others when a process ends, respawns those marked `respawn`. Returns the
/// first non-zero exit code, else 0.
///
/// Every child incarnation gets a participant id no running child holds, cycling through
/// kLaunchParticipantIds, so a respawned stage never reopens the ports of the process it replaces:
/// Fast DDS 2.9.1 would otherwise give it the dead process's id (the first free one), its SHM port
/// numbers with them, and the live peers would keep writing into the dead process's unlinked segments
/// until their port health check (1 s) gives up, once or twice (docs/deployment.md, Restarts).
int launch(const LaunchSpec& spec, bool single_process, const std::string& self_exe);

/// Fast DDS's default port mapping gives participant id n the unicast ports 7400 + 250·domain + 10/11 + 2n:
/// ids 0…119 stay inside the domain's 250 ports. A launch cycles through them (another launch on the
/// same host colliding with one is moved on by Fast DDS's port mutation, as without explicit ids).
constexpr int kLaunchParticipantIds = 120;

/// The id for the next child: the first after `last` (cyclically) that no running child holds.
int next_participant_id(int last, const std::set<int>& held);

/// Blocks SIGINT/SIGTERM in every thread and turns them into request_shutdown() on a dedicated thread.
/// Idempotent; run_process() and launch() call it first, offline commands keep the default action.
/// Call first thing in main(), before any DDS thread exists.
void install_signal_handling();
/// Blocks until request_shutdown() or a signal; returns the requested exit code.
int wait_for_shutdown();
bool shutdown_requested();

}  // namespace flexstereo::core

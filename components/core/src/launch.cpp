#include "flexstereo/core/launch.hpp"

#include <malloc.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <opencv2/core/utility.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "flexstereo/core/component.hpp"

extern char** environ;

namespace flexstereo::core {

namespace {

void retain_freed_memory() {
#ifdef __GLIBC__
  // 32 MB is glibc's largest mmap threshold on 64-bit; below it every block comes from the heap, which
  // is never trimmed, so freed pages stay mapped for the next allocation.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, -1);
#endif
}

// ${name} -> args[name], else the environment, else the default of ${name:-default}; anything else is an
// error naming the line.
std::string substitute(const std::string& path, const std::string& text,
                       const std::map<std::string, std::string>& args) {
  std::string out;
  size_t line = 1;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') ++line;
    if (text[i] == '$' && i + 1 < text.size() && text[i + 1] == '{') {
      const size_t end = text.find('}', i);
      if (end == std::string::npos) throw ConfigError(path + ":" + std::to_string(line) + ": unterminated ${");
      // ${name:-default} as in the shell.
      std::string name = text.substr(i + 2, end - i - 2);
      std::optional<std::string> fallback;
      if (const auto dash = name.find(":-"); dash != std::string::npos) {
        fallback = name.substr(dash + 2);
        name = name.substr(0, dash);
      }
      const auto it = args.find(name);
      const char* env = std::getenv(name.c_str());
      if (it != args.end()) {
        out += it->second;
      } else if (env) {
        out += env;
      } else if (fallback) {
        out += *fallback;
      } else {
        throw ConfigError(path + ":" + std::to_string(line) + ": ${" + name + "} is not set (give --arg " + name +
                          "=...)");
      }
      i = end;
      continue;
    }
    out += text[i];
  }
  return out;
}

}  // namespace

LaunchSpec LaunchSpec::load(const std::string& path, const std::map<std::string, std::string>& args) {
  LaunchSpec spec;
  spec.file = path;
  spec.args = args;
  std::ifstream f(path);
  if (!f) throw ConfigError(path + ": file not found");
  std::stringstream text;
  text << f.rdbuf();
  spec.root = ConfigNode::load_string(substitute(path, text.str(), args), path);
  const ConfigNode& r = spec.root;
  spec.qos_file = r.resolve_path(r.require<std::string>("qos"));
  if (r.has("qos_overlays")) {
    if (!r.yaml()["qos_overlays"].IsSequence()) throw r.error("qos_overlays", "must be a list of files");
    for (const auto& f : r.get<std::vector<std::string>>("qos_overlays", {})) spec.qos_overlays.push_back(r.resolve_path(f));
  }
  spec.participant_profile = r.get<std::string>("participant_profile", "");
  spec.ns = r.get<std::string>("namespace", spec.ns);
  spec.domain_id = r.get_int_in_range("domain_id", 0, 0, 232);
  spec.start_interval_s = r.get_in_range("start_interval_s", 0.0, 0.0, 10.0);
  spec.use_sim_time = r.get<bool>("use_sim_time", false);
  const ConfigNode roles = r.child("topic_roles");
  for (const std::string& topic : roles.keys()) {
    spec.topic_roles[topic] = roles.require<std::string>(topic);
  }
  const auto procs = r.children("processes");
  if (procs.empty()) throw r.error("processes", "at least one process is required");
  for (const ConfigNode& p : procs) {
    ProcessSpec ps;
    ps.name = p.require<std::string>("name");
    ps.respawn = p.get<bool>("respawn", false);
    ps.respawn_delay_s = p.get_in_range("respawn_delay_s", 0.5, 0.0, 60.0);
    ps.compute_threads = p.get_int_in_range("compute_threads", 0, 0, 256);
    ps.retain_memory = p.get<bool>("retain_memory", true);
    for (const ConfigNode& c : p.children("components")) {
      ComponentSpec cs;
      cs.type = c.require<std::string>("type");
      cs.name = c.get<std::string>("name", cs.type);
      cs.nice = c.get_int_in_range("nice", 0, 0, 19);
      if (c.has("params_file") && c.has("parameters")) {
        throw c.error("params_file", "give either params_file or parameters, not both");
      }
      if (c.has("params_file")) {
        const std::string file = c.resolve_path(c.require<std::string>("params_file"));
        try {
          cs.params = ConfigNode::load_file(file);
        } catch (const std::exception& e) {
          throw c.error("params_file", e.what());  // names the launch file too, not only the missing one
        }
      } else {
        cs.params = c.child("parameters");
        c.delegate("parameters");  // checked against what the component reads, after it is built
      }
      if (!ComponentRegistry::instance().has(cs.type)) {
        throw c.error("type", "unknown component type '" + cs.type + "' (see `flexstereo components`)");
      }
      ps.components.push_back(cs);
    }
    if (ps.components.empty()) throw p.error("components", "a process needs at least one component");
    for (const auto& other : spec.processes) {
      if (other.name == ps.name) throw p.error("name", "duplicate process name '" + ps.name + "'");
    }
    spec.processes.push_back(ps);
  }
  r.check_all_used();
  return spec;
}

const ProcessSpec& LaunchSpec::process(const std::string& name) const {
  for (const auto& p : processes) {
    if (p.name == name) return p;
  }
  throw ConfigError(file + ": no process named '" + name + "'");
}

int run_process(const LaunchSpec& spec, const std::vector<const ComponentSpec*>& components,
                const std::string& process_name, int participant_id) {
  install_signal_handling();  // before any DDS thread exists, so none of them takes SIGINT/SIGTERM
  for (const auto& p : spec.processes) {
    if (p.name != process_name) continue;
    if (p.compute_threads > 0) cv::setNumThreads(p.compute_threads);
    if (p.retain_memory) retain_freed_memory();
  }
  auto qos = std::make_shared<QosLibrary>();
  qos->load(spec.qos_file);
  for (const auto& f : spec.qos_overlays) qos->load(f);
  qos->set_topic_roles(spec.topic_roles);
  ParticipantOptions po;
  po.name = process_name;
  po.participant_profile = spec.participant_profile;
  po.domain_id = std::getenv("ROS_DOMAIN_ID") ? domain_id_from_env() : spec.domain_id;
  po.participant_id = participant_id;
  auto participant = std::make_shared<Participant>(po, qos);

  // Construction order = file order; teardown is the reverse, executors first, so no callback runs
  // into a half-destroyed component.
  std::vector<std::unique_ptr<Context>> contexts;
  std::vector<std::unique_ptr<Component>> instances;
  for (const ComponentSpec* cs : components) {
    try {
      contexts.push_back(std::make_unique<Context>(cs->name, spec.ns, participant, cs->params, spec.use_sim_time));
      if (cs->nice > 0) contexts.back()->executor().set_nice(cs->nice);
      instances.push_back(ComponentRegistry::instance().create(cs->type, *contexts.back()));
      cs->params.check_all_used();
    } catch (const std::exception& e) {
      for (auto& c : contexts) c->stop();
      throw std::runtime_error("process '" + process_name + "', component '" + cs->name + "' (" + cs->type +
                               "): " + e.what());
    }
    contexts.back()->log().info("started ({})", cs->type);
  }
  const int code = wait_for_shutdown();
  spdlog::info("[{}] shutting down", process_name);
  for (auto& c : contexts) c->stop();
  while (!instances.empty()) instances.pop_back();
  contexts.clear();
  participant.reset();
  return code;
}

namespace {

pid_t spawn_process(const std::string& self, const LaunchSpec& spec, const ProcessSpec& p, int participant_id) {
  std::vector<std::string> args = {self, "launch", spec.file, "--process", p.name, "--participant-id",
                                   std::to_string(participant_id)};
  for (const auto& [k, v] : spec.args) {
    args.push_back("--arg");
    args.push_back(k + "=" + v);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);  // the child installs its own handling
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, self.c_str(), nullptr, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("cannot start process '" + p.name + "': " + std::strerror(rc));
  spdlog::info("launch: process '{}' started (pid {}, participant id {})", p.name, pid, participant_id);
  return pid;
}

}  // namespace

int next_participant_id(int last, const std::set<int>& held) {
  for (int k = 1; k <= kLaunchParticipantIds; ++k) {
    const int id = (last + k) % kLaunchParticipantIds;
    if (!held.count(id)) return id;
  }
  throw std::runtime_error("launch: more than " + std::to_string(kLaunchParticipantIds) + " processes");
}

int launch(const LaunchSpec& spec, bool single_process, const std::string& self_exe) {
  install_signal_handling();  // SIGINT/SIGTERM stop the children in order
  if (single_process) {
    std::vector<const ComponentSpec*> all;
    for (const auto& p : spec.processes)
      for (const auto& c : p.components) all.push_back(&c);
    return run_process(spec, all, std::filesystem::path(spec.file).stem().string());
  }
  struct Child {
    const ProcessSpec* spec;
    std::chrono::steady_clock::time_point started;  // for its CPU share at exit
    int participant_id;
  };
  std::map<pid_t, Child> running;
  int last_id = -1;
  auto start = [&](const ProcessSpec& p) {
    std::set<int> held;
    for (const auto& kv : running) held.insert(kv.second.participant_id);
    last_id = next_participant_id(last_id, held);
    running[spawn_process(self_exe, spec, p, last_id)] = {&p, std::chrono::steady_clock::now(), last_id};
  };
  for (const auto& p : spec.processes) {
    if (!running.empty() && spec.start_interval_s > 0.0) {
      std::this_thread::sleep_for(std::chrono::duration<double>(spec.start_interval_s));
    }
    start(p);
  }
  int first_error = 0;
  bool stopping = false;
  auto stop_all = [&] {
    if (stopping) return;
    stopping = true;
    for (const auto& kv : running) kill(kv.first, SIGTERM);
  };
  auto deadline = std::chrono::steady_clock::time_point::max();
  while (!running.empty()) {
    int status = 0;
    rusage ru{};
    const pid_t pid = wait4(-1, &status, WNOHANG, &ru);
    if (pid > 0 && running.count(pid)) {
      const Child child = running[pid];
      running.erase(pid);
      const ProcessSpec* p = child.spec;
      const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - child.started).count();
      const double cpu_s = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
      const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      // The CPU it used, so a deployment can see what each stage costs beside the flight software.
      spdlog::log(clean ? spdlog::level::info : spdlog::level::warn,
                  "launch: process '{}' ended ({}{}) after {:.1f} s, CPU {:.1f} s ({:.2f} cores)", p->name,
                  WIFEXITED(status) ? "exit " : "signal ", WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
                  wall_s, cpu_s, wall_s > 0.0 ? cpu_s / wall_s : 0.0);
      if (!stopping && p->respawn && !clean) {
        std::this_thread::sleep_for(std::chrono::duration<double>(p->respawn_delay_s));
        start(*p);
        continue;
      }
      if (!clean && !stopping && first_error == 0) first_error = code;
      stop_all();
      deadline = std::min(deadline, std::chrono::steady_clock::now() + std::chrono::seconds(10));
      continue;
    }
    if (shutdown_requested() && !stopping) {
      stop_all();
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    }
    if (std::chrono::steady_clock::now() > deadline) {
      for (const auto& kv : running) {
        spdlog::warn("launch: process '{}' ignored SIGTERM, killing", kv.second.spec->name);
        kill(kv.first, SIGKILL);
      }
      deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return first_error;
}

}  // namespace flexstereo::core

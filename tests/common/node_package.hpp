#pragma once
// Tests against the npm reference clients (Foxglove, MCAP): a folder with package.json and scripts is
// copied into the build tree and `npm install`ed there at test time. ctest may run several test
// processes at once, so installs into one folder are serialised with flock and files are replaced
// atomically. No network: the caller skips.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

namespace flexstereo::test {

/// Runs `cmd` with /bin/sh, returns its stdout (add 2>&1 for stderr); *rc gets pclose()'s status.
inline std::string run_command(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    *rc = -1;
    return out;
  }
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  *rc = ::pclose(p);
  return out;
}

struct NodePackage {
  bool installed = false;
  std::string log;  // npm's output, for the skip message
};

/// Copies `files` from `src` to `work` and runs npm install there; installed when `probe` (a path
/// relative to work/node_modules, e.g. "@mcap/core") exists afterwards.
inline NodePackage install_node_package(const std::filesystem::path& src, const std::filesystem::path& work,
                                        const std::vector<std::string>& files, const std::string& probe) {
  namespace fs = std::filesystem;
  fs::create_directories(work);
  // Each file is replaced by a rename, never rewritten in place: another test process may be running
  // node on this folder right now, and must see the old file or the new one, whole.
  for (const auto& f : files) {
    const fs::path tmp = work / (f + ".tmp." + std::to_string(::getpid()));
    fs::copy_file(src / f, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, work / f);
  }
  NodePackage r;
  int rc = 0;
  r.log = run_command("cd '" + work.string() + "' && flock .npm-lock npm install --no-audit --no-fund 2>&1", &rc);
  r.installed = rc == 0 && fs::exists(work / "node_modules" / probe);
  return r;
}

}  // namespace flexstereo::test

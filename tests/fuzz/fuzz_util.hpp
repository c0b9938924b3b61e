#pragma once
// Shared by the libFuzzer targets: most readers take a path, so the input bytes go to a scratch file
// first (one folder per fuzzing process), and every expected error must name that file.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

namespace flexstereo::fuzz {

inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string d = std::string(tmp && *tmp ? tmp : "/tmp") + "/flexstereo_fuzz_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    // Removed at exit; a heap copy, since `dir` itself may be destroyed before atexit handlers run.
    static const std::string* keep = new std::string(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(*keep, ec);
    });
    return d;
  }();
  return dir;
}

inline std::string write_scratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), size);
  return path;
}

/// A reader's error must say which input it is about; one that does not is a finding, like a crash.
inline void expect_names(const std::exception& e, const std::string& input) {
  if (std::string(e.what()).find(input) == std::string::npos) {
    std::fprintf(stderr, "error does not name the input '%s': %s\n", input.c_str(), e.what());
    std::abort();
  }
}

}  // namespace flexstereo::fuzz

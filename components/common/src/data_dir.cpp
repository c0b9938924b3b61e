#include "flexstereo/common/data_dir.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace flexstereo {
namespace fs = std::filesystem;

std::string executable_path() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : exe.string();
}

std::vector<std::string> data_roots() {
  if (const char* env = std::getenv("FLEXSTEREO_DATA_DIR"); env && *env) return {env};
  std::vector<std::string> roots;
  if (const std::string exe = executable_path(); !exe.empty())
    roots.push_back((fs::path(exe).parent_path().parent_path() / "share" / "flexstereo").string());
  roots.push_back("/etc/flexstereo");
  roots.push_back(FLEXSTEREO_BUILD_SOURCE_DIR);
  return roots;
}

std::string find_data(const std::string& relative) {
  const std::vector<std::string> roots = data_roots();
  std::string searched;
  for (const std::string& r : roots) {
    const fs::path p = fs::path(r) / relative;
    if (fs::exists(p)) return p.string();
    searched += (searched.empty() ? "" : ", ") + r;
  }
  throw std::runtime_error(relative + " not found in " + searched +
                           " (install flexstereo, or set FLEXSTEREO_DATA_DIR to the directory holding bringup/)");
}

}  // namespace flexstereo

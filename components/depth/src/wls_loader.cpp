// Loads the WLS plugin (wls_plugin.hpp) with dlopen, once.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

#include "flexstereo/common/data_dir.hpp"
#include "wls_plugin.hpp"

namespace flexstereo::depth::wls {
namespace {

std::vector<std::string> candidates() {
  std::vector<std::string> c;
  if (const char* env = std::getenv("FLEXSTEREO_DEPTH_WLS_PLUGIN"); env && *env) c.emplace_back(env);
  if (const std::string exe = executable_path(); !exe.empty())
    c.push_back((std::filesystem::path(exe).parent_path().parent_path() / "lib" / "flexstereo" / kPluginFile).string());
#ifdef FLEXSTEREO_WLS_PLUGIN_BUILD_PATH
  c.emplace_back(FLEXSTEREO_WLS_PLUGIN_BUILD_PATH);
#endif
  return c;
}

}  // namespace

CreateFn load(std::string* why) {
  static std::once_flag once;
  static CreateFn fn = nullptr;
  static std::string error;
  std::call_once(once, [] {
    for (const std::string& path : candidates()) {
      if (!std::filesystem::exists(path)) {
        error += (error.empty() ? "" : "; ") + path + ": not there";
        continue;
      }
      void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // kept loaded for the process's life
      if (!h) {
        error += (error.empty() ? "" : "; ") + path + ": " + dlerror();
        continue;
      }
      fn = reinterpret_cast<CreateFn>(dlsym(h, kCreateSymbol));
      if (fn) return;
      error += (error.empty() ? "" : "; ") + path + ": no " + kCreateSymbol;
    }
  });
  if (!fn && why)
    *why = std::string(kPluginFile) + " (OpenCV contrib ximgproc) not found: " + (error.empty() ? "no candidate" : error);
  return fn;
}

}  // namespace flexstereo::depth::wls

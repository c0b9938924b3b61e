#pragma once
// Where the shipped data (bringup/ parameters and scenarios, tools/ scripts) is found at run time, so
// an installed binary uses its installed files and never silently falls back to built-in defaults.
#include <string>
#include <vector>

namespace flexstereo {

/// The running executable's path (/proc/self/exe); "" when it cannot be read. Installed files are found
/// relative to it (<prefix>/bin/flexstereo: <prefix>/share/flexstereo, <prefix>/lib/flexstereo).
std::string executable_path();

/// The roots searched, in order: $FLEXSTEREO_DATA_DIR (only it, when set); <executable>/../share/flexstereo
/// (installed); /etc/flexstereo (the container images' deployment configuration); the source tree the
/// binary was built from (build-tree runs).
std::vector<std::string> data_roots();

/// root/relative of the first root that holds `relative` (e.g. "bringup/params/eval.yaml"). Throws
/// std::runtime_error naming the file and every root searched when none has it.
std::string find_data(const std::string& relative);

}  // namespace flexstereo

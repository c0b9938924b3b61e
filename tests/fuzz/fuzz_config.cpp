// YAML configuration: ConfigNode and every options loader on the same text (each reads its own keys),
// the wing prior, sensor.yaml (StereoRig) and launch files. Every error must name the source (what the
// CLI prints); a crash, a sanitizer report or an error that does not say where is a finding.
#include <stdexcept>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/core/launch.hpp"
#include "flexstereo/depth/stereo_depth.hpp"
#include "flexstereo/filter/options.hpp"
#include "flexstereo/sim/options.hpp"
#include "flexstereo/vision/options.hpp"
#include "fuzz_util.hpp"

using namespace flexstereo;

namespace {

template <class F>
void expect_config_error(const std::string& source, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {  // the type matters less than the message naming the source
    fuzz::expect_names(e, source);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz.yaml";
  ConfigNode c;
  try {
    c = ConfigNode::load_string(text, source);
  } catch (const ConfigError& e) {
    fuzz::expect_names(e, source);
    return 0;
  }
  expect_config_error(source, [&] { filter::RelativeEkfOptions::from_config(c); });
  expect_config_error(source, [&] { vision::VisionOptions::from_config(c); });
  expect_config_error(source, [&] { depth::DepthOptions::from_config(c); });
  expect_config_error(source, [&] { sim::SimOptions::from_config(c); });
  expect_config_error(source, [&] { BaselinePrior::from_config(c).validate(source); });
  expect_config_error(source, [&] { StereoRig::from_config(c); });
  expect_config_error(source, [&] { c.check_all_used(); });
  // Launch files: from a file (relative paths resolve against it), ${...} substitution included. The
  // error may name the launch file or a file it refers to (params_file, qos): both live in scratch_dir.
  const std::string launch = fuzz::write_scratch("launch.yaml", data, size);
  expect_config_error(fuzz::scratch_dir(), [&] { core::LaunchSpec::load(launch, {{"dataset", "/nonexistent"}}); });
  return 0;
}

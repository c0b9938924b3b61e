// QoS profile XML (QosLibrary::load: tinyxml2 pre-check, then Fast DDS's own XML parser). Errors must be
// QosError naming the file. Profiles Fast DDS accepted stay registered in the process, so a repeated
// profile name is rejected from then on: that is fine, the rejection path is exercised too.
#include "flexstereo/core/qos.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = flexstereo::fuzz::write_scratch("qos.xml", data, size);
  try {
    flexstereo::core::QosLibrary lib;
    lib.load(path);
    for (const auto& r : lib.writer_roles()) lib.check_role(r, true);
  } catch (const flexstereo::core::QosError& e) {
    flexstereo::fuzz::expect_names(e, path);
  }
  return 0;
}

// MCAP reader (components/record): summary/index path and the scan that recovers cut-short files,
// chunk decompression (zstd, lz4), CRCs, messages outside chunks, Metadata records. Errors are
// std::runtime_error naming the file.
#include <stdexcept>

#include "flexstereo/record/mcap.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = flexstereo::fuzz::write_scratch("in.mcap", data, size);
  try {
    flexstereo::record::Reader r(path);
    size_t bytes = 0;
    for (const auto& ix : r.metadata_indexes()) bytes += r.read_metadata(ix).metadata.size();
    r.for_each([&](const flexstereo::record::MessageView& v) { bytes += v.message.data.size(); });
    (void)r.read_messages();
    (void)bytes;
  } catch (const std::runtime_error& e) {
    flexstereo::fuzz::expect_names(e, path);
  }
  return 0;
}

// The reference TypeScript reader (@mcap/core, indexed and streaming) opens files from our writer.
// npm install runs at test time in a copy of tests/record/js in the build tree; no network -> skip.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "flexstereo_msgs/ros2msg_schemas.hpp"
#include "mcap_test_data.hpp"
#include "node_package.hpp"

namespace fs = std::filesystem;
using namespace flexstereo::record;

namespace {

using flexstereo::test::run_command;

class McapJs : public ::testing::TestWithParam<Compression> {
 protected:
  static void SetUpTestSuite() {
    const auto pkg = flexstereo::test::install_node_package(FLEXSTEREO_RECORD_JS_DIR, FLEXSTEREO_RECORD_JS_WORK,
                                                            {"package.json", "read_mcap.mjs"}, "@mcap/core");
    installed_ = pkg.installed;
    log_ = pkg.log;
  }
  static inline bool installed_ = false;
  static inline std::string log_;
};

TEST_P(McapJs, IndexedAndStreamReadersSeeOurChannelsAndMessages) {
  if (!installed_) GTEST_SKIP() << "npm install of @mcap/core failed (offline?); npm said:\n" << log_;
  const std::string path = test::temp_path("js_" + (GetParam() == Compression::none ? std::string("none") : to_string(GetParam())));
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 32 * 1024;
  const auto w = test::write_sample(path, opt, 800, true);

  int rc = 0;
  const std::string out = run_command("node '" + std::string(FLEXSTEREO_RECORD_JS_WORK) + "/read_mcap.mjs' '" + path + "' 2>&1", &rc);
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  std::map<uint16_t, uint64_t> counts;
  for (const auto& m : w.messages) ++counts[m.channel_id];

  for (const char* which : {"indexed", "stream"}) {
    SCOPED_TRACE(which);
    const auto& r = j.at(which);
    EXPECT_EQ(r.at("profile"), "ros2");
    ASSERT_EQ(r.at("channels").size(), w.topics.size());
    for (const auto& c : r.at("channels")) {
      const int id = c.at("id");
      const auto& [topic, type] = w.topics.at(id - 1);
      EXPECT_EQ(c.at("topic"), topic);
      EXPECT_EQ(c.at("messageEncoding"), "cdr");
      EXPECT_EQ(c.at("schemaName"), type);
      EXPECT_EQ(c.at("schemaEncoding"), "ros2msg");
      EXPECT_EQ(c.at("schemaLength").get<std::size_t>(), std::string(flexstereo_msgs::ros2msg_schema(type)).size());
      EXPECT_NE(c.at("qos").get<std::string>().find("history: 1"), std::string::npos);
      EXPECT_EQ(c.at("messages").get<uint64_t>(), counts[uint16_t(id)]);
    }
    // rosbag2's Metadata record: through the summary's metadata index, and in the data section.
    const auto& md = r.at("metadata").at("rosbag2");
    EXPECT_EQ(md.at("keys"), nlohmann::json::array({"ROS_DISTRO", "serialized_metadata"}));
    EXPECT_GT(md.at("serializedLength").get<int>(), 500);
  }
  EXPECT_EQ(j.at("indexed").at("metadataIndexCount").get<int>(), 1);
  const auto& ix = j.at("indexed");
  EXPECT_EQ(ix.at("statisticsMessageCount").get<std::size_t>(), w.messages.size());
  EXPECT_GT(ix.at("chunkCount").get<int>(), 1);
  EXPECT_TRUE(ix.at("ordered").get<bool>()) << "McapIndexedReader must yield log-time order";
  EXPECT_EQ(ix.at("firstBytes"), nlohmann::json::array({0, 1, 0, 0})) << "CDR encapsulation header kept";
  EXPECT_TRUE(j.at("stream").at("footer").get<bool>());
  EXPECT_TRUE(j.at("stream").at("done").get<bool>());
  fs::remove(path);
}

TEST_F(McapJs, StreamReaderAgreesOnAFileCutShort) {
  if (!installed_) GTEST_SKIP() << "npm install of @mcap/core failed (offline?); npm said:\n" << log_;
  const std::string path = test::temp_path("js_cut");
  WriterOptions opt;
  opt.chunk_size = 8 * 1024;
  test::write_sample(path, opt, 600, false);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size * 3 / 5);  // mid-way through some chunk
  Reader ours(path);
  ASSERT_TRUE(ours.truncated());
  std::map<uint16_t, uint64_t> counts;
  for (const auto& m : ours.read_messages()) ++counts[m.channel_id];
  ASSERT_FALSE(counts.empty());

  int rc = 0;
  const std::string out = run_command("node '" + std::string(FLEXSTEREO_RECORD_JS_WORK) + "/read_mcap.mjs' '" + path +
                              "' --stream-only 2>&1", &rc);
  ASSERT_EQ(rc, 0) << out;
  const auto s = nlohmann::json::parse(out).at("stream");
  EXPECT_FALSE(s.at("done").get<bool>()) << "the reference reader must see the file as incomplete";
  EXPECT_FALSE(s.at("footer").get<bool>());
  for (const auto& c : s.at("channels")) EXPECT_EQ(c.at("messages").get<uint64_t>(), counts[uint16_t(c.at("id").get<int>())]);
  fs::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapJs,
                         ::testing::Values(Compression::none, Compression::lz4, Compression::zstd),
                         [](const auto& i) { return i.param == Compression::none ? std::string("none") : to_string(i.param); });

}  // namespace

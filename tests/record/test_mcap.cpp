// MCAP writer/reader: round trips per compression, recovery of files cut short, CRC and format errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "flexstereo/record/mcap.hpp"
#include "flexstereo/record/ros2.hpp"
#include "flexstereo_msgs/ros2msg_schemas.hpp"
#include "mcap_test_data.hpp"

namespace fs = std::filesystem;
using namespace flexstereo::record;
using flexstereo::record::test::Written;
using flexstereo::record::test::dump;
using flexstereo::record::test::expect_same;
using flexstereo::record::test::slurp;

namespace {


class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, ManyMessagesOnSeveralChannels) {
  const std::string path = test::temp_path("roundtrip_" + std::string(GetParam() == Compression::none ? "none" : to_string(GetParam())));
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 16 * 1024;
  const Written w = test::write_sample(path, opt, 3000, /*shuffle_times=*/true);

  Reader r(path);
  EXPECT_TRUE(r.has_summary());
  EXPECT_FALSE(r.truncated());
  EXPECT_EQ(r.profile(), "ros2");
  ASSERT_EQ(r.channels().size(), w.topics.size());
  for (const auto& [id, ch] : r.channels()) {
    const auto& t = w.topics.at(id - 1);
    EXPECT_EQ(ch.topic, t.first);
    EXPECT_EQ(ch.message_encoding, "cdr");
    EXPECT_EQ(ch.metadata.at("ros_topic"), t.first);
    EXPECT_EQ(ch.metadata.at("dds_topic"), "rt" + t.first);
    EXPECT_NE(ch.metadata.at("offered_qos_profiles").find("reliability:"), std::string::npos);
    const auto& s = r.schemas().at(ch.schema_id);
    EXPECT_EQ(s.name, t.second);
    EXPECT_EQ(s.encoding, "ros2msg");
    EXPECT_EQ(s.data, flexstereo_msgs::ros2msg_schema(t.second));
  }
  EXPECT_EQ(r.schemas().size(), 3u) << "two topics share one type; its schema must be written once";
  EXPECT_GT(r.chunks().size(), 5u);
  for (const auto& c : r.chunks()) EXPECT_EQ(c.compression, to_string(GetParam()));
  EXPECT_EQ(r.statistics().message_count, w.messages.size());
  EXPECT_EQ(r.statistics().chunk_count, r.chunks().size());
  const auto got = r.read_messages();
  expect_same(got, w.sorted());
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end(), [](auto& a, auto& b) { return a.log_time < b.log_time; }));

  // for_each resolves channel and schema for every message.
  std::size_t n = 0;
  r.for_each([&](const MessageView& v) {
    ASSERT_NE(v.schema, nullptr);
    EXPECT_EQ(v.channel.id, v.message.channel_id);
    ++n;
  });
  EXPECT_EQ(n, w.messages.size());
  fs::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Compressions, RoundTrip,
                         ::testing::Values(Compression::none, Compression::lz4, Compression::zstd),
                         [](const auto& i) { return i.param == Compression::none ? std::string("none") : to_string(i.param); });

TEST(Truncation, ReadsEveryCompleteChunkAtRandomCutPoints) {
  const std::string path = test::temp_path("full");
  WriterOptions opt;
  opt.chunk_size = 8 * 1024;
  const Written w = test::write_sample(path, opt, 1500, /*shuffle_times=*/false);
  const auto bytes = slurp(path);
  Reader full(path);
  const auto chunks = full.chunks();
  ASSERT_GT(chunks.size(), 10u);

  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> cut(chunks.front().offset, bytes.size() - 1);
  std::vector<std::size_t> cuts{chunks.front().offset, chunks.back().offset + chunks.back().length, bytes.size() - 1};
  for (int i = 0; i < 40; ++i) cuts.push_back(cut(rng));
  const std::string cut_path = test::temp_path("cut");
  for (const std::size_t p : cuts) {
    dump(cut_path, bytes, p);
    // Messages have increasing log times, so a complete chunk holds exactly those up to its end time.
    uint64_t last_end = 0;
    bool any = false;
    for (const auto& c : chunks)
      if (c.offset + c.length <= p) { last_end = c.message_end_time; any = true; }
    std::vector<Message> want;
    for (const auto& m : w.messages)
      if (any && m.log_time <= last_end) want.push_back(m);
    Reader r(cut_path);
    EXPECT_FALSE(r.has_summary()) << "cut at " << p;
    EXPECT_EQ(r.channels().size(), w.topics.size());
    SCOPED_TRACE("cut at " + std::to_string(p) + " of " + std::to_string(bytes.size()));
    expect_same(r.read_messages(), want);
  }
  fs::remove(path);
  fs::remove(cut_path);
}

TEST(Truncation, ShorterThanMagicIsAClearError) {
  const std::string path = test::temp_path("tiny");
  dump(path, {0x89, 'M', 'C'}, 3);
  try {
    Reader r(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not an MCAP file"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(Crc, CorruptedChunkIsDetectedAndNamesTheFile) {
  const std::string path = test::temp_path("crc_chunk");
  WriterOptions opt;
  opt.compression = Compression::none;
  opt.chunk_size = 8 * 1024;
  test::write_sample(path, opt, 300, false);
  auto bytes = slurp(path);
  const auto c = Reader(path).chunks().at(1);
  bytes[c.offset + c.length / 2] ^= 0x5A;  // inside the chunk's records
  dump(path, bytes, bytes.size());
  Reader r(path);  // summary is intact
  try {
    r.read_messages();
    FAIL() << "expected a CRC error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("CRC mismatch"), std::string::npos) << msg;
    EXPECT_NE(msg.find(std::to_string(c.offset)), std::string::npos) << msg;
  }
  fs::remove(path);
}

TEST(Crc, CorruptedSummaryFallsBackToTheScanWithAWarning) {
  const std::string path = test::temp_path("crc_summary");
  const Written w = test::write_sample(path, {}, 200, false);
  auto bytes = slurp(path);
  bytes[bytes.size() - 8 - 29 - 40] ^= 0x01;  // a summary offset record, just before the footer
  dump(path, bytes, bytes.size());
  Reader r(path);
  EXPECT_FALSE(r.has_summary());
  EXPECT_FALSE(r.truncated()) << "the data section is complete";
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_NE(r.warnings()[0].find(path), std::string::npos) << r.warnings()[0];
  EXPECT_NE(r.warnings()[0].find("summary CRC mismatch"), std::string::npos) << r.warnings()[0];
  EXPECT_EQ(r.channels().size(), w.topics.size());
  expect_same(r.read_messages(), w.sorted());
  ASSERT_EQ(r.metadata_indexes().size(), 1u) << "found by the scan";
  EXPECT_EQ(r.metadata_indexes()[0].name, "rosbag2");
  fs::remove(path);
}

TEST(Ros2, QosYamlAndBadInput) {
  const auto be = offered_qos_yaml({false, true, 1});
  EXPECT_NE(be.find("reliability: 2"), std::string::npos);
  EXPECT_NE(be.find("durability: 1"), std::string::npos);
  EXPECT_NE(be.find("depth: 1\n"), std::string::npos);
  const std::string path = test::temp_path("bad");
  Ros2Writer w(path);
  EXPECT_THROW(w.add_topic("/x", "no_pkg/msg/Nope"), std::runtime_error);
  EXPECT_THROW(w.add_topic("x", "sensor_msgs/msg/Imu"), std::runtime_error);
  EXPECT_THROW(w.write(9, 0, nullptr, 0), std::runtime_error);
  EXPECT_THROW(parse_compression("gzip"), std::runtime_error);
  w.close();
  fs::remove(path);
}

}  // namespace

#include <sstream>

#include "flexstereo/record/cli.hpp"

namespace {
TEST(Cli, InfoSummarisesCompleteAndCutShortFiles) {
  const std::string path = test::temp_path("cli");
  test::write_sample(path, {}, 100, false);
  auto run_info = [&] {
    CLI::App app("t");
    add_mcap_command(app);
    std::stringstream out;
    auto* old = std::cout.rdbuf(out.rdbuf());
    try {
      app.parse(std::vector<std::string>{path, "info", "mcap"});  // CLI11 takes reversed argv
    } catch (...) {
      std::cout.rdbuf(old);
      throw;
    }
    std::cout.rdbuf(old);
    return out.str();
  };
  const std::string full = run_info();
  EXPECT_NE(full.find("complete"), std::string::npos) << full;
  EXPECT_NE(full.find("100 messages"), std::string::npos) << full;
  EXPECT_NE(full.find("/flexstereo/imu1  sensor_msgs/msg/Imu  [cdr]  25 msgs"), std::string::npos) << full;
  fs::resize_file(path, fs::file_size(path) - 100);  // into the summary: data section still complete
  EXPECT_NE(run_info().find("summary missing"), std::string::npos);
  fs::resize_file(path, fs::file_size(path) * 3 / 5);
  EXPECT_NE(run_info().find("cut short"), std::string::npos);
  fs::remove(path);
}
}  // namespace

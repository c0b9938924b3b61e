// Streaming reader: overlapping chunks merged in log-time order, summary-less and zero-filled files,
// messages outside chunks, a corrupt chunk after earlier messages, bounded memory; rosbag2's metadata record.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "flexstereo/record/cli.hpp"
#include "flexstereo/record/mcap.hpp"
#include "flexstereo/record/ros2.hpp"
#include "mcap_test_data.hpp"

namespace fs = std::filesystem;
using namespace flexstereo::record;
using flexstereo::record::test::Written;
using flexstereo::record::test::dump;
using flexstereo::record::test::expect_same;
using flexstereo::record::test::slurp;

namespace {

uint64_t le64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
/// The footer's summary_start: where the data section (and its data end record) ends.
uint64_t summary_start(const std::vector<uint8_t>& b) { return le64(b.data() + b.size() - 8 - 29 + 9); }

std::vector<Message> streamed(const Reader& r) {
  std::vector<Message> out;
  r.for_each([&](const MessageView& v) { out.push_back(v.message); });
  return out;
}


class Stream : public ::testing::TestWithParam<Compression> {};

TEST_P(Stream, OverlappingChunksAreMergedInLogTimeOrder) {
  // Two interleaved time ranges, chunks closed by hand: every chunk overlaps several others in time.
  const std::string path = test::temp_path("overlap");
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 1 << 30;
  std::vector<Message> want;
  {
    Writer w(path, opt);
    const uint16_t s = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", "");
    const uint16_t a = w.add_channel(s, "/a", "cdr"), b = w.add_channel(s, "/b", "cdr");
    std::mt19937 rng(3);
    std::uniform_int_distribution<uint64_t> t(0, 1'000'000);
    for (int chunk = 0; chunk < 30; ++chunk) {
      for (int i = 0; i < 40; ++i) {
        Message m;
        m.channel_id = i % 2 ? a : b;
        m.sequence = uint32_t(chunk * 40 + i);
        m.log_time = 5'000'000 + t(rng) + uint64_t(chunk) * 20'000;  // wide, overlapping windows
        m.data.assign(std::size_t(8 + i), uint8_t(chunk));
        w.write(m.channel_id, m.log_time, m.log_time, m.data.data(), m.data.size(), m.sequence);
        want.push_back(m);
      }
      w.flush_chunk();
    }
    w.close();
  }
  std::stable_sort(want.begin(), want.end(), [](auto& x, auto& y) { return x.log_time < y.log_time; });
  Reader r(path);
  ASSERT_TRUE(r.has_summary());
  EXPECT_TRUE(r.warnings().empty());
  ASSERT_EQ(r.chunks().size(), 30u);
  expect_same(streamed(r), want, /*publish_time=*/false);
  fs::remove(path);
}

TEST_P(Stream, SummaryMissingButDataSectionComplete) {
  const std::string path = test::temp_path("nosummary");
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 8 * 1024;
  const Written w = test::write_sample(path, opt, 1200, /*shuffle_times=*/true);
  auto bytes = slurp(path);
  bytes.resize(std::size_t(summary_start(bytes)));  // data end kept: summary, footer and magic gone
  dump(path, bytes);
  Reader r(path);
  EXPECT_FALSE(r.has_summary());
  EXPECT_FALSE(r.truncated());
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_NE(r.warnings()[0].find("no summary"), std::string::npos) << r.warnings()[0];
  EXPECT_EQ(r.channels().size(), w.topics.size());
  EXPECT_GT(r.chunks().size(), 10u);
  expect_same(streamed(r), w.sorted(), /*publish_time=*/false);
  EXPECT_TRUE(r.metadata("rosbag2").has_value()) << "the metadata record sits in the data section";
  fs::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Compressions, Stream, ::testing::Values(Compression::lz4, Compression::zstd),
                         [](const auto& i) { return to_string(i.param); });

TEST(StreamRecovery, ZeroFilledTailAfterPowerLossReadsTheCompleteChunks) {
  // A file system may leave a power-cut file at its allocated size, the unwritten part reading as zeros.
  const std::string path = test::temp_path("zeros");
  WriterOptions opt;
  opt.chunk_size = 8 * 1024;
  const Written w = test::write_sample(path, opt, 1000, false);
  const auto full = Reader(path).chunks();
  auto bytes = slurp(path);
  const std::size_t cut = std::size_t(full[full.size() / 2].offset + 100);  // inside the middle chunk
  bytes.resize(cut);
  bytes.resize(cut + 300'000, 0);
  dump(path, bytes);
  Reader r(path);
  EXPECT_TRUE(r.truncated());
  ASSERT_EQ(r.warnings().size(), 1u);
  const std::string& warn = r.warnings()[0];
  EXPECT_NE(warn.find("cut short"), std::string::npos) << warn;
  EXPECT_NE(warn.find(path), std::string::npos) << warn;
  // The middle chunk's record claims more bytes than the zeros hold? No: its length is intact, so the
  // zeros are inside its body and its CRC/codec fails; chunks before it are whole.
  std::vector<Message> got;
  try {
    r.for_each([&](const MessageView& v) { got.push_back(v.message); });
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(full[full.size() / 2].offset)), std::string::npos) << e.what();
  }
  uint64_t last_end = full[full.size() / 2 - 1].message_end_time;
  std::vector<Message> want;
  for (const auto& m : w.messages)
    if (m.log_time <= last_end) want.push_back(m);
  expect_same(got, want, /*publish_time=*/false);
  fs::remove(path);
}

TEST(StreamRecovery, ZerosAfterTheLastCompleteChunkEndTheScanWithAWarning) {
  const std::string path = test::temp_path("zeros2");
  WriterOptions opt;
  opt.chunk_size = 8 * 1024;
  const Written w = test::write_sample(path, opt, 1000, false);
  const auto full = Reader(path).chunks();
  auto bytes = slurp(path);
  const auto& c = full[full.size() / 2];
  const std::size_t cut = std::size_t(c.offset + c.length);  // right after a whole chunk
  bytes.resize(cut);
  bytes.resize(cut + 4096, 0);
  dump(path, bytes);
  Reader r(path);
  EXPECT_TRUE(r.truncated());
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_NE(r.warnings()[0].find("zero bytes"), std::string::npos) << r.warnings()[0];
  std::vector<Message> want;
  for (const auto& m : w.messages)
    if (m.log_time <= c.message_end_time) want.push_back(m);
  expect_same(streamed(r), want, /*publish_time=*/false);
  fs::remove(path);
}

TEST(StreamRecovery, CorruptChunkThrowsAfterEveryEarlierMessage) {
  const std::string path = test::temp_path("corrupt_stream");
  WriterOptions opt;
  opt.compression = Compression::none;
  opt.chunk_size = 8 * 1024;
  const Written w = test::write_sample(path, opt, 600, false);
  auto bytes = slurp(path);
  const auto chunks = Reader(path).chunks();
  const auto& bad = chunks.at(4);
  bytes[std::size_t(bad.offset + bad.length / 2)] ^= 0x5A;
  dump(path, bytes);
  Reader r(path);
  std::size_t n = 0;
  try {
    r.for_each([&](const MessageView&) { ++n; });
    FAIL() << "expected a CRC error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("CRC mismatch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(bad.offset)), std::string::npos) << e.what();
  }
  std::size_t before = 0;
  for (const auto& m : w.messages) before += m.log_time < bad.message_start_time;
  EXPECT_EQ(n, before);
  fs::remove(path);
}

// A file written without chunks (the spec allows Message records directly in the data section): built by
// hand, with and without its summary.
struct Raw {
  std::vector<uint8_t> b{0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  template <typename T> static void put(std::vector<uint8_t>& o, T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) o.push_back(uint8_t(uint64_t(v) >> (8 * i)));
  }
  static void str(std::vector<uint8_t>& o, const std::string& s) { put<uint32_t>(o, uint32_t(s.size())); o.insert(o.end(), s.begin(), s.end()); }
  uint64_t rec(uint8_t op, const std::vector<uint8_t>& c) {
    const uint64_t at = b.size();
    b.push_back(op);
    put<uint64_t>(b, c.size());
    b.insert(b.end(), c.begin(), c.end());
    return at;
  }
};

TEST(StreamLoose, MessagesOutsideChunksAreRead) {
  Raw f;
  std::vector<uint8_t> c;
  Raw::str(c, "ros2");
  Raw::str(c, "handmade");
  f.rec(0x01, c);
  c.clear();
  Raw::put<uint16_t>(c, 1);
  Raw::str(c, "std_msgs/msg/String");
  Raw::str(c, "ros2msg");
  Raw::str(c, "string data");
  f.rec(0x03, c);
  c.clear();
  Raw::put<uint16_t>(c, 7);
  Raw::put<uint16_t>(c, 1);
  Raw::str(c, "/chatter");
  Raw::str(c, "cdr");
  Raw::put<uint32_t>(c, 0);
  f.rec(0x04, c);
  std::vector<Message> want;
  for (int i = 0; i < 5000; ++i) {  // > one 4 MiB run
    Message m;
    m.channel_id = 7;
    m.sequence = uint32_t(i);
    m.log_time = 1000 + uint64_t((i * 7919) % 5000);  // out of order
    m.data.assign(std::size_t(1000 + i % 13), uint8_t(i));
    c.clear();
    Raw::put<uint16_t>(c, m.channel_id);
    Raw::put<uint32_t>(c, m.sequence);
    Raw::put<uint64_t>(c, m.log_time);
    Raw::put<uint64_t>(c, m.log_time);
    c.insert(c.end(), m.data.begin(), m.data.end());
    f.rec(0x05, c);
    want.push_back(m);
  }
  std::stable_sort(want.begin(), want.end(), [](auto& x, auto& y) { return x.log_time < y.log_time; });
  const std::string path = test::temp_path("loose");
  // Cut short: no data end, no footer.
  dump(path, f.b);
  {
    Reader r(path);
    EXPECT_TRUE(r.truncated());
    EXPECT_EQ(r.profile(), "ros2");
    EXPECT_EQ(r.library(), "handmade");
    ASSERT_GE(r.chunks().size(), 2u);
    EXPECT_TRUE(r.chunks()[0].loose_messages);
    expect_same(streamed(r), want, /*publish_time=*/false);
  }
  // Complete: data end, a summary with schema, channel and statistics but no chunk index, footer.
  c.clear();
  Raw::put<uint32_t>(c, 0);
  f.rec(0x0F, c);
  const uint64_t summary = f.b.size();
  c.clear();
  Raw::put<uint64_t>(c, want.size());
  Raw::put<uint16_t>(c, 1);
  Raw::put<uint32_t>(c, 1);
  Raw::put<uint32_t>(c, 0);
  Raw::put<uint32_t>(c, 0);
  Raw::put<uint32_t>(c, 0);
  Raw::put<uint64_t>(c, 1000);
  Raw::put<uint64_t>(c, 5999);
  Raw::put<uint32_t>(c, 0);
  f.rec(0x0B, c);
  c.clear();
  Raw::put<uint64_t>(c, summary);
  Raw::put<uint64_t>(c, 0);
  Raw::put<uint32_t>(c, 0);  // no summary CRC
  f.rec(0x02, c);
  f.b.insert(f.b.end(), {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  dump(path, f.b);
  {
    Reader r(path);
    EXPECT_TRUE(r.has_summary());
    EXPECT_FALSE(r.truncated());
    EXPECT_TRUE(r.warnings().empty()) << r.warnings()[0];
    EXPECT_EQ(r.statistics().message_count, want.size());
    EXPECT_EQ(r.channels().size(), 1u) << "channel found by the scan";
    expect_same(streamed(r), want, /*publish_time=*/false);
  }
  fs::remove(path);
}

TEST(Rosbag2Metadata, RecordHoldsTheBagMetadataYaml) {
  const std::string path = test::temp_path("rosbag2_meta");
  const Written w = test::write_sample(path, {}, 400, /*shuffle_times=*/true);
  Reader r(path);
  EXPECT_EQ(r.statistics().metadata_count, 1u);
  ASSERT_EQ(r.metadata_indexes().size(), 1u);
  const auto m = r.metadata("rosbag2");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->metadata.at("ROS_DISTRO"), "jazzy");
  const YAML::Node root = YAML::Load(m->metadata.at("serialized_metadata"));
  const YAML::Node n = root["rosbag2_bagfile_information"];
  ASSERT_TRUE(n.IsMap());
  EXPECT_EQ(n["version"].as<int>(), 9);
  EXPECT_EQ(n["storage_identifier"].as<std::string>(), "mcap");
  uint64_t t0 = UINT64_MAX, t1 = 0;
  std::map<uint16_t, uint64_t> per_channel;
  for (const auto& msg : w.messages) {
    t0 = std::min(t0, msg.log_time);
    t1 = std::max(t1, msg.log_time);
    ++per_channel[msg.channel_id];
  }
  EXPECT_EQ(n["starting_time"]["nanoseconds_since_epoch"].as<uint64_t>(), t0);
  EXPECT_EQ(n["duration"]["nanoseconds"].as<uint64_t>(), t1 - t0);
  EXPECT_EQ(n["message_count"].as<uint64_t>(), w.messages.size());
  const YAML::Node topics = n["topics_with_message_count"];
  ASSERT_TRUE(topics.IsSequence());
  ASSERT_EQ(topics.size(), w.topics.size());
  for (std::size_t i = 0; i < topics.size(); ++i) {
    const YAML::Node t = topics[i]["topic_metadata"];
    EXPECT_EQ(t["name"].as<std::string>(), w.topics[i].first);
    EXPECT_EQ(t["type"].as<std::string>(), w.topics[i].second);
    EXPECT_EQ(t["serialization_format"].as<std::string>(), "cdr");
    EXPECT_EQ(t["type_description_hash"].as<std::string>(), "");
    EXPECT_EQ(topics[i]["message_count"].as<uint64_t>(), per_channel[uint16_t(i + 1)]);
    // offered_qos_profiles is itself YAML in a string, as rosbag2 stores it (version 9: policy names).
    const YAML::Node qos = YAML::Load(t["offered_qos_profiles"].as<std::string>());
    ASSERT_TRUE(qos.IsSequence());
    ASSERT_EQ(qos.size(), 1u);
    EXPECT_EQ(qos[0]["history"].as<std::string>(), "keep_last");
    EXPECT_EQ(qos[0]["depth"].as<int>(), 10);
    EXPECT_EQ(qos[0]["reliability"].as<std::string>(), w.topics[i].first == "/flexstereo/image" ? "best_effort" : "reliable");
    EXPECT_EQ(qos[0]["durability"].as<std::string>(), "volatile");
    EXPECT_EQ(qos[0]["deadline"]["sec"].as<int64_t>(), 2147483647);
    EXPECT_EQ(qos[0]["liveliness"].as<std::string>(), "automatic");
  }
  EXPECT_EQ(n["compression_format"].as<std::string>(), "");
  EXPECT_EQ(n["compression_mode"].as<std::string>(), "");
  const std::string file = fs::path(path).filename().string();
  ASSERT_EQ(n["relative_file_paths"].size(), 1u);
  EXPECT_EQ(n["relative_file_paths"][0].as<std::string>(), file);
  ASSERT_EQ(n["files"].size(), 1u);
  EXPECT_EQ(n["files"][0]["path"].as<std::string>(), file);
  EXPECT_EQ(n["files"][0]["message_count"].as<uint64_t>(), w.messages.size());
  EXPECT_EQ(n["files"][0]["duration"]["nanoseconds"].as<uint64_t>(), t1 - t0);
  EXPECT_TRUE(n["custom_data"].IsNull());
  EXPECT_EQ(n["ros_distro"].as<std::string>(), "jazzy");

  // `flexstereo mcap info` shows it.
  CLI::App app("t");
  add_mcap_command(app);
  std::stringstream out;
  auto* old = std::cout.rdbuf(out.rdbuf());
  app.parse(std::vector<std::string>{path, "info", "mcap"});  // CLI11 takes reversed argv
  std::cout.rdbuf(old);
  EXPECT_NE(out.str().find("metadata 'rosbag2': ROS_DISTRO=jazzy serialized_metadata (rosbag2 metadata version 9, "
                           "storage mcap, 400 messages on 4 topics"),
            std::string::npos)
      << out.str();
  fs::remove(path);
}

#if defined(__SANITIZE_ADDRESS__)
#define FLEXSTEREO_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FLEXSTEREO_ASAN 1
#endif
#endif

long resident_bytes() {
  std::ifstream f("/proc/self/statm");
  long size = 0, resident = 0;
  f >> size >> resident;
  return resident * ::sysconf(_SC_PAGESIZE);
}

TEST(StreamMemory, ResidentGrowthFollowsTheChunkNotTheFile) {
#ifdef FLEXSTEREO_ASAN
  GTEST_SKIP() << "ASan's quarantine keeps freed memory resident";
#endif
  // ~200 MB of 700 kB "image pairs" and small "IMU" messages in 4 MiB chunks, uncompressed (the worst case
  // for memory: nothing shrinks).
  const std::string path = test::temp_path("rss");
  WriterOptions opt;
  opt.compression = Compression::none;
  opt.chunk_size = 4 << 20;
  {
    Ros2Writer w(path, opt);
    const uint16_t img = w.add_topic("/img", "sensor_msgs/msg/Image"), imu = w.add_topic("/imu", "sensor_msgs/msg/Imu");
    std::vector<uint8_t> pair(720 * 480 * 2 + 4, 7), small(300, 1);
    uint64_t t = 1'000'000'000;
    for (int i = 0; i < 290; ++i) {
      w.write(img, t, pair.data(), pair.size());
      for (int k = 0; k < 20; ++k) w.write(imu, t + uint64_t(k) * 5'000'000, small.data(), small.size());
      t += 100'000'000;
    }
    w.close();
  }
  ASSERT_GT(fs::file_size(path), 190u << 20);
  Reader r(path);
  uint64_t largest = 0;
  for (const auto& c : r.chunks()) largest = std::max(largest, c.length);
  const long before = resident_bytes();
  long peak = before;
  std::size_t n = 0, bytes = 0;
  r.for_each([&](const MessageView& v) {
    bytes += v.message.data.size();
    if (++n % 16 == 0) peak = std::max(peak, resident_bytes());
  });
  EXPECT_EQ(n, 290u * 21u);
  const long growth = peak - before;
  std::cout << "file " << (fs::file_size(path) >> 20) << " MiB, largest chunk " << (largest >> 10) << " KiB, resident growth "
            << (growth >> 10) << " KiB\n";
  EXPECT_LT(growth, long(2 * largest + (16 << 20))) << "streaming must not hold the file";
  fs::remove(path);
}

}  // namespace

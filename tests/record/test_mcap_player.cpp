// mcap_player over real DDS: a recording made by mcap_recorder replays byte-identical CDR in order with
// the recorded spacing; a file cut short replays up to its last complete chunk; a corrupt chunk stops the
// replay after everything before it; a channel of an unknown type is skipped.
#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/record/player.hpp"
#include "dds_participant.hpp"

namespace flexstereo::record {
void register_record_components();
}

using namespace flexstereo;
using namespace flexstereo::record;
using namespace std::chrono_literals;

namespace {

std::vector<uint8_t> imu_cdr(int i) {
  msg::Imu m;
  m.header().stamp(msg::to_time(1000 + i));
  m.header().frame_id("i1");
  m.angular_velocity().x(0.25 * i);
  sensor_msgs::msg::dds_::Imu_PubSubType ts;
  eprosima::fastrtps::rtps::SerializedPayload_t p(ts.getSerializedSizeProvider(&m)());
  EXPECT_TRUE(ts.serialize(&m, &p));
  return {p.data, p.data + p.length};
}

struct Received {
  std::mutex m;
  std::vector<std::vector<uint8_t>> payloads;
  std::vector<int64_t> t_ns;
  bool writer_reliable = false, writer_transient_local = false;  // the player's writer, from the topic graph
  size_t size() {
    std::lock_guard<std::mutex> l(m);
    return payloads.size();
  }
};

class PlayerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    record::register_record_components();
    participant_ = test::test_participant(test::test_domain(100, 100), "player_test");
  }
  std::string path(const std::string& name) {
    return ::testing::TempDir() + "mcap_player_" + std::to_string(::getpid()) + "_" + name + ".mcap";
  }
  /// Plays `file` with `extra` parameters into a raw subscriber of `topic`; returns when `expect`
  /// messages arrived (or after a timeout).
  void play(const std::string& file, const std::string& extra, const std::string& topic, const std::string& role,
            size_t expect, Received& got) {
    core::Context listener("listener", "/", participant_, ConfigNode());
    auto sub = core::create_raw_subscription(listener, "sensor_msgs/msg/Imu", topic, role,
                                             [&got](const uint8_t* d, std::size_t n, const core::MessageInfo&) {
                                               std::lock_guard<std::mutex> l(got.m);
                                               got.payloads.emplace_back(d, d + n);
                                               got.t_ns.push_back(core::Context::now_ns());
                                             });
    core::Context ctx("mcap_player", "/", participant_,
                      ConfigNode::load_string("file: " + file +
                                                  "\nmin_subscribers: 1\nshutdown_when_done: false\n"
                                                  "drain_s: 0\n" + extra,
                                              "player params"));
    auto player = core::ComponentRegistry::instance().create("mcap_player", ctx);
    for (int k = 0; k < 400 && got.size() < expect; ++k) std::this_thread::sleep_for(25ms);
    std::this_thread::sleep_for(200ms);  // nothing beyond `expect` may follow
    for (const auto& e : participant_->topic_graph().endpoints())
      if (e.writer && e.local && e.ros_topic == topic) {
        got.writer_reliable = e.reliable;
        got.writer_transient_local = e.transient_local;
      }
    ctx.stop();
    player.reset();
    listener.stop();
  }
  std::shared_ptr<core::Participant> participant_;
};

TEST_F(PlayerTest, ReplaysRecordingWithIdenticalPayloadsAndSpacing) {
  const std::string file = path("roundtrip");
  const int n = 25;
  {
    // Record: a talker publishes Imu with uneven spacing (10..40 ms), mcap_recorder writes it.
    core::Context rec_ctx("recorder", "/flexstereo_test", participant_,
                          ConfigNode::load_string("out: " + file + "\ntopics: {imu: sensor_msgs/msg/Imu}\n", "rec"));
    core::Context talker("talker", "/flexstereo_test", participant_, ConfigNode());
    auto recorder = core::ComponentRegistry::instance().create("mcap_recorder", rec_ctx);
    auto pub = talker.create_publisher<msg::Imu>("imu", "state");
    ASSERT_TRUE(pub->wait_for_matched(1, 5s));
    sensor_msgs::msg::dds_::Imu_PubSubType ts;
    for (int i = 0; i < n; ++i) {
      msg::Imu m;
      const auto cdr = imu_cdr(i);
      eprosima::fastrtps::rtps::SerializedPayload_t p(uint32_t(cdr.size()));
      std::copy(cdr.begin(), cdr.end(), p.data);
      p.length = uint32_t(cdr.size());
      ASSERT_TRUE(ts.deserialize(&p, &m));
      ASSERT_TRUE(pub->publish(m));
      std::this_thread::sleep_for(std::chrono::milliseconds(10 + 10 * (i % 4)));
    }
    ASSERT_TRUE(pub->wait_for_acknowledgments(5s));
    std::this_thread::sleep_for(100ms);
    rec_ctx.stop();
  }
  const auto recorded = record::Reader(file).read_messages();
  ASSERT_EQ(recorded.size(), size_t(n));

  Received got;
  play(file, "", "/flexstereo_test/imu", "state", n, got);
  ASSERT_EQ(got.payloads.size(), size_t(n));
  EXPECT_TRUE(got.writer_reliable);  // recorded from a `state` writer: reliable, volatile
  EXPECT_FALSE(got.writer_transient_local);
  std::vector<double> err_ms;
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(got.payloads[i], recorded[i].data) << i;
    EXPECT_EQ(got.payloads[i], imu_cdr(i)) << i;
    if (i > 0) {
      const double want = double(recorded[i].log_time - recorded[i - 1].log_time) * 1e-6;
      err_ms.push_back(std::abs(double(got.t_ns[i] - got.t_ns[i - 1]) * 1e-6 - want));
    }
  }
  // Spacing follows the recording: the typical gap error is small against the 10..40 ms gaps, and the
  // whole replay spans the recorded span.
  std::sort(err_ms.begin(), err_ms.end());
  EXPECT_LT(err_ms[err_ms.size() / 2], 5.0);
  const double span_rec = double(recorded.back().log_time - recorded.front().log_time) * 1e-9;
  const double span_got = double(got.t_ns.back() - got.t_ns.front()) * 1e-9;
  EXPECT_NEAR(span_got, span_rec, 0.15 * span_rec + 0.02);

  // rate 4: the same messages in a quarter of the time (range check, not a speed floor).
  Received fast;
  play(file, "rate: 4\n", "/flexstereo_test/imu", "state", n, fast);
  ASSERT_EQ(fast.payloads.size(), size_t(n));
  EXPECT_EQ(fast.payloads.back(), recorded.back().data);
  EXPECT_NEAR(double(fast.t_ns.back() - fast.t_ns.front()) * 1e-9, span_rec / 4, 0.15 * span_rec / 4 + 0.02);
  std::filesystem::remove(file);
}

/// 60 Imu messages in chunks of about 10, latched QoS metadata, plus a channel of a type we lack.
std::vector<Message> write_chunked(const std::string& file) {
  Ros2Writer w(file, WriterOptions{"ros2", "flexstereo", Compression::zstd, 1 << 16});
  const uint16_t imu = w.add_topic("/flexstereo_test/replay_imu", "sensor_msgs/msg/Imu", OfferedQos{true, true, 1});
  Writer& raw = w.writer();
  const uint16_t s = raw.add_schema("foo_msgs/msg/Bar", "ros2msg", "int32 x");
  const uint16_t foo = raw.add_channel(s, "/flexstereo_test/foo", "cdr");
  for (int i = 0; i < 60; ++i) {
    const auto cdr = imu_cdr(i);
    w.write(imu, 1'000'000'000ull + uint64_t(i) * 1'000'000ull, cdr.data(), cdr.size());
    const uint8_t bar[8] = {0, 1, 0, 0, 7, 0, 0, 0};
    raw.write(foo, 1'000'000'000ull + uint64_t(i) * 1'000'000ull, 0, bar, sizeof bar);
    if (i % 10 == 9) w.flush_chunk();
  }
  w.close();
  return Reader(file).read_messages();
}

TEST_F(PlayerTest, CutShortFileReplaysUpToLastCompleteChunk) {
  const std::string file = path("cut");
  write_chunked(file);
  const auto size = std::filesystem::file_size(file);
  std::filesystem::resize_file(file, size * 55 / 100);
  Reader cut(file);
  ASSERT_TRUE(cut.truncated());
  std::vector<std::vector<uint8_t>> want;
  for (const auto& m : cut.read_messages())
    if (cut.channels().at(m.channel_id).topic == "/flexstereo_test/replay_imu") want.push_back(m.data);
  ASSERT_GT(want.size(), 0u);
  ASSERT_LT(want.size(), 60u);

  // rate 0: as fast as the reliable reader (depth 100) acknowledges; latched metadata -> latched writer.
  Received got;
  play(file, "rate: 0\n", "/flexstereo_test/replay_imu", "state", want.size(), got);
  EXPECT_EQ(got.payloads, want);
  EXPECT_TRUE(got.writer_reliable);
  EXPECT_TRUE(got.writer_transient_local);
  std::filesystem::remove(file);
}

// Like `ros2 bag play --clock`: /clock follows the replayed log times (1.000 ... 1.059 s here).
TEST_F(PlayerTest, PublishesClockFromTheReplayedLogTimes) {
  const std::string file = path("clock");
  write_chunked(file);
  core::Context listener("clock_listener", "/", participant_, ConfigNode());
  std::mutex m;
  std::vector<int64_t> clock;
  auto sub = listener.create_subscription<msg::Clock>("/clock", "clock", [&](const msg::Clock& c, const core::MessageInfo&) {
    std::lock_guard<std::mutex> l(m);
    clock.push_back(msg::to_ns(c.clock()));
  });
  Received got;
  play(file, "rate: 0.5\nclock_rate_hz: 1000\n", "/flexstereo_test/replay_imu", "state", 60, got);
  ASSERT_EQ(got.size(), 60u);
  std::lock_guard<std::mutex> l(m);
  ASSERT_GT(clock.size(), 5u);
  for (size_t i = 0; i < clock.size(); ++i) {
    EXPECT_GE(clock[i], 1'000'000'000LL);
    EXPECT_LE(clock[i], 1'059'000'000LL);
    if (i > 0) {
      EXPECT_GE(clock[i], clock[i - 1]);
    }
  }
  listener.stop();
  std::filesystem::remove(file);
}

TEST_F(PlayerTest, CorruptChunkStopsAfterEverythingBeforeIt) {
  const std::string file = path("corrupt");
  write_chunked(file);
  Reader intact(file);
  ASSERT_GE(intact.chunks().size(), 4u);
  const ChunkInfo bad = intact.chunks()[2];
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(bad.offset + bad.length - 20));
    const char x = 0x5a;
    f.write(&x, 1);
  }
  // The library reports the file and the chunk offset ...
  Playback pb(file, PlaybackOptions{{"/flexstereo_test/replay_imu"}, 0.0, 1e9, 0.0, false});
  PlaybackItem item;
  size_t before = 0;
  try {
    while (pb.next(item)) ++before;
    FAIL() << "corrupt chunk not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("offset " + std::to_string(bad.offset)), std::string::npos) << e.what();
  }
  EXPECT_EQ(before, 20u);  // the two chunks before the corrupt one

  // ... and the component publishes exactly those before stopping.
  Received got;
  play(file, "rate: 0\n", "/flexstereo_test/replay_imu", "state", before, got);
  ASSERT_EQ(got.payloads.size(), before);
  for (size_t i = 0; i < before; ++i) EXPECT_EQ(got.payloads[i], imu_cdr(int(i)));
  std::filesystem::remove(file);
}

TEST(Playback, RangeRateAndLoop) {
  const std::string file = ::testing::TempDir() + "mcap_playback_" + std::to_string(::getpid()) + ".mcap";
  write_chunked(file);
  PlaybackOptions o;
  o.topics = {"/flexstereo_test/replay_imu"};
  o.start_s = 0.010;
  o.end_s = 0.0195;  // log times 10..19 ms after the first
  o.rate = 2.0;
  o.loop = true;
  Playback pb(file, o);
  PlaybackItem it;
  std::vector<int64_t> due;
  for (int k = 0; k < 20 && pb.next(it); ++k) {
    EXPECT_EQ(it.message.log_time, 1'000'000'000ull + uint64_t(10 + k % 10) * 1'000'000ull) << k;
    EXPECT_EQ(it.loop, uint32_t(k / 10));
    due.push_back(it.due_ns);
  }
  ASSERT_EQ(due.size(), 20u);
  EXPECT_EQ(due[1] - due[0], 500'000);    // 1 ms at rate 2
  EXPECT_EQ(due[10] - due[9], 500'000);   // the loop restarts one mean interval later
  EXPECT_THROW(Playback(file, PlaybackOptions{{"/nope"}}), std::invalid_argument);
  EXPECT_EQ(parse_offered_qos(offered_qos_yaml({false, false, 5}))->reliable, false);
  EXPECT_TRUE(parse_offered_qos(offered_qos_yaml({true, true, 1}))->transient_local);
  EXPECT_FALSE(parse_offered_qos("not: [a, list").has_value());
  std::filesystem::remove(file);
}

}  // namespace

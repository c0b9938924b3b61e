// mcap_recorder over a real DDS participant: the recorded payloads are the CDR bytes the publisher sent.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/record/mcap.hpp"
#include "dds_participant.hpp"
#include <fastdds/rtps/common/SerializedPayload.h>

namespace flexstereo::record {
void register_record_components();
}

using namespace flexstereo;
using namespace std::chrono_literals;

TEST(McapRecorder, RecordsPublishedImuAsCdr) {
  auto participant = test::test_participant(test::test_domain(100, 100), "record_test");
  const std::string path = ::testing::TempDir() + "mcap_recorder_" + std::to_string(::getpid()) + ".mcap";
  const auto params = ConfigNode::load_string("out: " + path +
                                                  "\ncompression: lz4\nflush_period_s: 0.05\n"
                                                  "topics: {imu: sensor_msgs/msg/Imu}\n",
                                              "test params");
  record::register_record_components();
  core::Context rec_ctx("recorder", "/flexstereo_test", participant, params);
  core::Context talker("talker", "/flexstereo_test", participant, ConfigNode());
  auto recorder = core::ComponentRegistry::instance().create("mcap_recorder", rec_ctx);
  auto pub = talker.create_publisher<msg::Imu>("imu", "state");
  ASSERT_TRUE(pub->wait_for_matched(1, 5s));
  std::vector<msg::Imu> sent(20);
  for (int i = 0; i < 20; ++i) {
    sent[i].header().stamp(msg::to_time(1000 + i));
    sent[i].header().frame_id("imu1");
    sent[i].angular_velocity().x(0.5 * i);
    ASSERT_TRUE(pub->publish(sent[i]));
  }
  // The file is readable while being written (chunks are flushed every 50 ms): wait for all 20.
  std::size_t seen = 0;
  for (int k = 0; k < 100 && seen < 20; ++k) {
    std::this_thread::sleep_for(50ms);
    try {
      seen = record::Reader(path).read_messages().size();
    } catch (const std::exception&) {
      seen = 0;  // between creating the file and writing its header (a slow, sanitized run)
    }
  }
  EXPECT_EQ(seen, 20u);
  rec_ctx.stop();
  recorder.reset();

  record::Reader r(path);
  EXPECT_TRUE(r.has_summary());
  ASSERT_EQ(r.channels().size(), 1u);
  const auto& ch = r.channels().begin()->second;
  EXPECT_EQ(ch.topic, "/flexstereo_test/imu");
  EXPECT_EQ(ch.message_encoding, "cdr");
  EXPECT_EQ(ch.metadata.at("dds_topic"), "rt/flexstereo_test/imu");
  EXPECT_EQ(r.schemas().at(ch.schema_id).name, "sensor_msgs/msg/Imu");
  const auto msgs = r.read_messages();
  ASSERT_EQ(msgs.size(), 20u);
  sensor_msgs::msg::dds_::Imu_PubSubType ts;
  for (int i = 0; i < 20; ++i) {
    eprosima::fastrtps::rtps::SerializedPayload_t want(ts.getSerializedSizeProvider(&sent[i])());
    ASSERT_TRUE(ts.serialize(&sent[i], &want));
    EXPECT_EQ(msgs[i].data, std::vector<uint8_t>(want.data, want.data + want.length)) << i;
    EXPECT_GT(msgs[i].log_time, 0u);
  }
  std::filesystem::remove(path);
}

// Interop with Cyclone DDS 0.10 (ROS 2's other common RMW): a Cyclone peer process built by idlc from the
// same IDL exchanges samples with Fast DDS on loopback, in both directions, for sensor_msgs/Imu,
// flexstereo_msgs/BaselineEstimate and a 720x480 mono8 StereoImagePair (~690 KB). Contents follow the
// deterministic pattern of cyclone_pattern.h / interop_pattern.hpp and are compared field by field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <random>

#include "dds_test_util.hpp"
#include "fill_diff.hpp"
#include "interop_pattern.hpp"
#include "peer_process.hpp"
#include "topics.hpp"

namespace {
using namespace msgs_test;
using std::chrono::milliseconds;

constexpr milliseconds kMatchTimeout{15000};
constexpr milliseconds kSampleTimeout{10000};
constexpr uint32_t kSocketBuffer = 4u << 20;  // 690 KB samples: docs/performance.md (capped by rmem_max)
constexpr long kFromCycloneSeed = 1, kToCycloneSeed = 2;  // as in cyclone_peer.c

struct World {
  int domain = 0;
  std::string prefix;
  std::unique_ptr<PeerProcess> peer;
  std::unique_ptr<Participant> participant;
};
World* world = nullptr;

template <class T, class PubSubType>
void cyclone_to_fastdds(const char* ros_name) {
  SCOPED_TRACE(ros_name);
  auto* r = world->participant->reader<PubSubType>(topic_name(world->prefix, "from_cyclone", ros_name));
  ASSERT_TRUE(wait_until([&] { return matched(r) > 0; }, kMatchTimeout))
      << "no Cyclone writer matched within " << kMatchTimeout.count() << " ms; peer output:\n"
      << world->peer->output();
  auto got = std::make_unique<T>();
  ASSERT_TRUE(take_one(r, *got, kSampleTimeout)) << "no sample from Cyclone within " << kSampleTimeout.count() << " ms";
  auto expected = std::make_unique<T>();
  interop::Pat pat{kFromCycloneSeed};
  interop::fill(pat, *expected);
  EXPECT_EQ(diff(*expected, *got, ros_name), "");
  world->participant->remove(r);
}

template <class T, class PubSubType>
void fastdds_to_cyclone(const char* ros_name) {
  SCOPED_TRACE(ros_name);
  auto* w = world->participant->writer<PubSubType>(topic_name(world->prefix, "to_cyclone", ros_name));
  ASSERT_TRUE(wait_until([&] { return matched(w) > 0; }, kMatchTimeout))
      << "no Cyclone reader matched within " << kMatchTimeout.count() << " ms; peer output:\n"
      << world->peer->output();
  auto sample = std::make_unique<T>();
  interop::Pat pat{kToCycloneSeed};
  interop::fill(pat, *sample);
  ASSERT_TRUE(w->write(sample.get()));
  const std::string ok = std::string("ok ") + ros_name, bad = std::string("FAIL ") + ros_name;
  const bool seen = wait_until([&] {
    world->peer->wait_for_line(ok, milliseconds(20));
    return world->peer->output().find(ok + "\n") != std::string::npos ||
           world->peer->output().find(bad) != std::string::npos;
  }, kSampleTimeout);
  ASSERT_TRUE(seen) << "Cyclone did not report the sample within " << kSampleTimeout.count()
                    << " ms; peer output:\n" << world->peer->output();
  EXPECT_TRUE(world->peer->output().find(bad) == std::string::npos) << "Cyclone saw a wrong field; peer output:\n"
                                                                    << world->peer->output();
  world->participant->remove(w);
}

using flexstereo_msgs::msg::dds_::BaselineEstimate_;
using flexstereo_msgs::msg::dds_::BaselineEstimate_PubSubType;
using flexstereo_msgs::msg::dds_::StereoImagePair_;
using flexstereo_msgs::msg::dds_::StereoImagePair_PubSubType;
using sensor_msgs::msg::dds_::Imu_;
using sensor_msgs::msg::dds_::Imu_PubSubType;

TEST(CycloneToFastDds, Imu) { cyclone_to_fastdds<Imu_, Imu_PubSubType>("sensor_msgs/Imu"); }
TEST(CycloneToFastDds, BaselineEstimate) {
  cyclone_to_fastdds<BaselineEstimate_, BaselineEstimate_PubSubType>("flexstereo_msgs/BaselineEstimate");
}
TEST(CycloneToFastDds, StereoImagePair720x480) {
  cyclone_to_fastdds<StereoImagePair_, StereoImagePair_PubSubType>("flexstereo_msgs/StereoImagePair");
}
TEST(FastDdsToCyclone, Imu) { fastdds_to_cyclone<Imu_, Imu_PubSubType>("sensor_msgs/Imu"); }
TEST(FastDdsToCyclone, BaselineEstimate) {
  fastdds_to_cyclone<BaselineEstimate_, BaselineEstimate_PubSubType>("flexstereo_msgs/BaselineEstimate");
}
TEST(FastDdsToCyclone, StereoImagePair720x480) {
  fastdds_to_cyclone<StereoImagePair_, StereoImagePair_PubSubType>("flexstereo_msgs/StereoImagePair");
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (::testing::GTEST_FLAG(list_tests)) return RUN_ALL_TESTS();
  std::random_device rd;
  World w;
  w.domain = static_cast<int>(1 + rd() % 200);
  w.prefix = "flexstereo_interop_" + std::to_string(getpid()) + "_" + std::to_string(rd() % 100000);
  std::printf("domain %d, topics rt/%s/...\n", w.domain, w.prefix.c_str());
  try {
    w.peer = std::make_unique<PeerProcess>(std::vector<std::string>{
        CYCLONE_PEER_PATH, "--domain", std::to_string(w.domain), "--prefix", w.prefix, "--lifetime", "300"});
    if (!w.peer->wait_for_line("ready", milliseconds(20000))) {
      std::fprintf(stderr, "interop_cyclone_peer did not start; its output:\n%s\n", w.peer->output().c_str());
      return 1;
    }
    ParticipantOptions o;
    o.domain = w.domain;
    o.loopback_only = true;
    o.socket_buffer_bytes = kSocketBuffer;
    w.participant = std::make_unique<Participant>(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "setup failed: %s\n", e.what());
    return 1;
  }
  world = &w;
  const int rc = RUN_ALL_TESTS();
  world = nullptr;
  w.participant.reset();
  w.peer.reset();
  return rc;
}

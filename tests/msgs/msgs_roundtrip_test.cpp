// Every message type compiled into flexstereo_msgs crosses real DDS between two processes and back:
// this process fills every field with random non-default values (random sequence sizes), the peer
// process (msgs_roundtrip_peer) echoes it, and the echo must equal what was sent, field by field.
// Also: the registered DDS type names are the ROS 2 ones (pkg::msg::dds_::Name_).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

#include "dds_test_util.hpp"
#include "fill_diff.hpp"
#include "peer_process.hpp"
#include "topics.hpp"

namespace {
using namespace msgs_test;
using std::chrono::milliseconds;

constexpr milliseconds kMatchTimeout{15000};  // discovery is 0.02-2.6 s here (measured on the development machine)
constexpr milliseconds kEchoTimeout{10000};

// One peer process and one participant for the whole run; a random domain and a per-run topic prefix
// keep concurrent runs apart.
struct World {
  int domain = 0;
  std::string prefix;
  std::unique_ptr<PeerProcess> peer;
  std::unique_ptr<Participant> participant;
  uint64_t seed = 0;
};
World* world = nullptr;

std::string dds_name(const std::string& ros_name) {  // "sensor_msgs/Imu" -> sensor_msgs::msg::dds_::Imu_
  const auto slash = ros_name.find('/');
  return ros_name.substr(0, slash) + "::msg::dds_::" + ros_name.substr(slash + 1) + "_";
}

template <class T, class PubSubType>
void round_trip(const char* ros_name) {
  SCOPED_TRACE(std::string(ros_name) + ", seed " + std::to_string(world->seed));
  ASSERT_TRUE(world->peer->alive()) << "msgs_roundtrip_peer died; its output:\n" << world->peer->output();
  Participant& p = *world->participant;
  auto* w = p.writer<PubSubType>(topic_name(world->prefix, "ping", ros_name));
  auto* r = p.reader<PubSubType>(topic_name(world->prefix, "pong", ros_name));
  ASSERT_TRUE(wait_until([&] { return matched(w) > 0 && matched(r) > 0; }, kMatchTimeout))
      << "peer endpoints did not match within " << kMatchTimeout.count() << " ms (writer matched "
      << matched(w) << ", reader matched " << matched(r) << ")";

  Rng rng(world->seed ^ std::hash<std::string>{}(ros_name));
  auto sent = std::make_unique<T>();  // some samples are ~100 KB+: keep them off the stack
  fill(*sent, rng);
  ASSERT_EQ(w->write(sent.get()), true) << "write failed";
  auto got = std::make_unique<T>();
  ASSERT_TRUE(take_one(r, *got, kEchoTimeout)) << "no echo within " << kEchoTimeout.count() << " ms";
  EXPECT_EQ(diff(*sent, *got, ros_name), "");
  EXPECT_TRUE(*sent == *got);
  p.remove(w);
  p.remove(r);
}

struct TypeCase {
  const char* ros_name;
  void (*round_trip)(const char*);
  std::string (*registered_name)();
};
const std::vector<TypeCase> kCases = {
#define MSGS_CASE(T, PST, NAME) {NAME, &round_trip<T, PST>, [] { return PST().getName() ? std::string(PST().getName()) : std::string(); }},
    MSGS_FOR_EACH_TYPE(MSGS_CASE)
#undef MSGS_CASE
};

void PrintTo(const TypeCase& c, std::ostream* os) { *os << c.ros_name; }

class RoundTrip : public ::testing::TestWithParam<TypeCase> {};

TEST_P(RoundTrip, RegisteredNameIsRos2) {
  EXPECT_EQ(GetParam().registered_name(), dds_name(GetParam().ros_name));
}

TEST_P(RoundTrip, EveryFieldSurvivesTwoProcesses) { GetParam().round_trip(GetParam().ros_name); }

std::string case_name(const ::testing::TestParamInfo<TypeCase>& info) {
  std::string n = info.param.ros_name;
  for (char& c : n)
    if (c == '/') c = '_';
  return n;
}
INSTANTIATE_TEST_SUITE_P(AllTypes, RoundTrip, ::testing::ValuesIn(kCases), case_name);

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (::testing::GTEST_FLAG(list_tests)) return RUN_ALL_TESTS();  // no DDS needed to list
  std::random_device rd;
  World w;
  w.seed = (uint64_t{rd()} << 32) | rd();
  if (const char* s = std::getenv("MSGS_TEST_SEED")) w.seed = std::strtoull(s, nullptr, 10);
  w.domain = static_cast<int>(1 + w.seed % 200);  // domains 1..200; 0 is everyone's default
  w.prefix = "flexstereo_msgs_test_" + std::to_string(getpid()) + "_" + std::to_string(w.seed % 100000);
  std::printf("seed %llu (MSGS_TEST_SEED to repeat), domain %d, topics rt/%s/...\n",
              static_cast<unsigned long long>(w.seed), w.domain, w.prefix.c_str());
  try {
    w.peer = std::make_unique<PeerProcess>(std::vector<std::string>{
        MSGS_PEER_PATH, "--domain", std::to_string(w.domain), "--prefix", w.prefix, "--lifetime", "300"});
    if (!w.peer->wait_for_line("ready", milliseconds(20000))) {
      std::fprintf(stderr, "msgs_roundtrip_peer did not start; its output:\n%s\n", w.peer->output().c_str());
      return 1;
    }
    w.participant = std::make_unique<Participant>(ParticipantOptions{w.domain});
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

// ros_discovery_info as ROS 2's other RMW sees it: our runtime (core::Participant + Context) announces a
// node with one reader and one writer; the Cyclone DDS peer (cyclone_peer.c) reads ros_discovery_info and
// must print that node with the right counts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <random>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "dds_participant.hpp"
#include "peer_process.hpp"

using namespace flexstereo;
using std::chrono::milliseconds;

TEST(CycloneReadsRosDiscoveryInfo, FindsOurNodeAndItsEndpoints) {
  std::random_device rd;
  const int domain = static_cast<int>(1 + rd() % 200);
  msgs_test::PeerProcess peer({CYCLONE_PEER_PATH, "--domain", std::to_string(domain), "--prefix",
                               "flexstereo_graph_" + std::to_string(getpid()), "--lifetime", "60"});
  ASSERT_TRUE(peer.wait_for_line("ready", milliseconds(20000))) << peer.output();

  auto participant = test::test_participant(domain, "graph_probe_process", INTEROP_QOS_FILE);
  core::Context ctx("graph_probe", "/flexstereo_interop", participant, ConfigNode());
  auto pub = ctx.create_publisher<msg::Imu>("imu", "state");
  auto sub = ctx.create_subscription<msg::Imu>("imu_in", "state", [](const msg::Imu&, const core::MessageInfo&) {});

  const std::string expected = "graph /flexstereo_interop graph_probe readers=1 writers=1";
  EXPECT_TRUE(peer.wait_for_line(expected, milliseconds(20000)))
      << "Cyclone did not see '" << expected << "'; its output:\n" << peer.output();
  ctx.stop();
}

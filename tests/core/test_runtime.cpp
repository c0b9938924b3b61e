// Publisher/Subscription/Context over a real DDS participant (intra-process delivery).
#include <gtest/gtest.h>

#include <unistd.h>

#include <condition_variable>
#include <fstream>
#include <future>
#include <thread>
#include <mutex>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "dds_participant.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {


std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

// A talker and a listener on one test participant (intra-process delivery).
struct TalkerListener {
  std::shared_ptr<core::Participant> participant = test::test_participant(test::test_domain(100, 100), "core_test");
  core::Context talker{"talker", "/flexstereo_test", participant, ConfigNode()};
  core::Context listener{"listener", "/flexstereo_test", participant, ConfigNode()};
};

}  // namespace

TEST(Qos, LoadsBringupProfiles) {
  auto q = test::load_qos();
  for (const char* role : {"sensor", "state", "latched", "image_pair", "image", "camera", "clock", "service"}) {
    EXPECT_NO_THROW(q->check_role(role, true)) << role;
    EXPECT_NO_THROW(q->check_role(role, false)) << role;
  }
  EXPECT_THROW(q->check_role("nonexistent", true), core::QosError);
}

TEST(Qos, MalformedXmlNamesFileAndLine) {
  const std::string path = write_temp("bad_qos.xml", "<dds>\n<profiles>\n<data_writer profile_name='x'>\n</dds>\n");
  core::QosLibrary q;
  try {
    q.load(path);
    FAIL() << "expected QosError";
  } catch (const core::QosError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
  }
}

TEST(Runtime, PublishSubscribeThroughContexts) {
  TalkerListener contexts;
  core::Context &talker = contexts.talker, &listener = contexts.listener;

  std::mutex m;
  std::condition_variable cv;
  std::vector<int64_t> stamps;
  auto sub = listener.create_subscription<msg::Imu>("imu", "state", [&](const msg::Imu& imu, const core::MessageInfo&) {
    std::lock_guard<std::mutex> lock(m);
    stamps.push_back(msg::to_ns(imu.header().stamp()));
    cv.notify_all();
  });
  auto pub = talker.create_publisher<msg::Imu>("imu", "state");
  ASSERT_TRUE(pub->wait_for_matched(1, 5s));
  EXPECT_EQ(pub->ros_topic(), "/flexstereo_test/imu");
  for (int i = 0; i < 20; ++i) {
    msg::Imu imu;
    imu.header().stamp(msg::to_time(1000 + i));
    imu.angular_velocity().x(i);
    ASSERT_TRUE(pub->publish(imu));
  }
  std::unique_lock<std::mutex> lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return stamps.size() == 20; })) << stamps.size();
  for (int i = 0; i < 20; ++i) EXPECT_EQ(stamps[i], 1000 + i);
}

// supersede_after_s: samples that waited longer than it while the executor was busy are handed over
// as one, the newest, and counted as superseded; a plain subscription beside it gets every one in order.
TEST(Runtime, SupersedingSubscriptionHandsOverTheNewestOfAStaleBacklog) {
  TalkerListener contexts;
  core::Context &talker = contexts.talker, &listener = contexts.listener;
  std::mutex m;
  std::condition_variable cv;
  std::vector<int64_t> latest, every, fresh;
  std::vector<uint64_t> superseded;
  const auto record = [&](std::vector<int64_t>& into, const msg::Imu& imu) {
    std::lock_guard<std::mutex> lock(m);
    into.push_back(msg::to_ns(imu.header().stamp()));
    cv.notify_all();
  };
  core::SubscriptionOptions newest;
  newest.supersede_after_s = 0.05;  // the backlog below waits 0.1 s
  auto sub_latest = listener.create_subscription<msg::Imu>(
      "imu_latest", "state",
      [&](const msg::Imu& imu, const core::MessageInfo& i) {
        superseded.push_back(i.superseded);
        record(latest, imu);
      },
      newest);
  auto sub_every = listener.create_subscription<msg::Imu>(
      "imu_latest", "state", [&](const msg::Imu& imu, const core::MessageInfo&) { record(every, imu); });
  core::SubscriptionOptions patient;
  patient.supersede_after_s = 10.0;  // the backlog is fresh for it: every sample, in order
  auto sub_fresh = listener.create_subscription<msg::Imu>(
      "imu_latest", "state", [&](const msg::Imu& imu, const core::MessageInfo&) { record(fresh, imu); }, patient);
  auto pub = talker.create_publisher<msg::Imu>("imu_latest", "state");
  ASSERT_TRUE(pub->wait_for_matched(3, 5s));
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> busy;
  listener.executor().post([released, &busy] {  // the stage is busy: everything below queues behind it
    busy.set_value();
    released.wait();
  });
  busy.get_future().wait();
  for (int i = 0; i < 5; ++i) {
    msg::Imu imu;
    imu.header().stamp(msg::to_time(1000 + i));
    ASSERT_TRUE(pub->publish(imu));
  }
  // All five in both backlogged readers (delivery may lag publish() on a loaded machine), and older than
  // the 0.05 s the superseding one waits for.
  for (int k = 0; k < 500 && (sub_latest->unread() < 5 || sub_fresh->unread() < 5); ++k) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(sub_latest->unread(), 5u);
  ASSERT_EQ(sub_fresh->unread(), 5u);
  std::this_thread::sleep_for(100ms);
  release.set_value();
  std::unique_lock<std::mutex> lock(m);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return every.size() == 5 && fresh.size() == 5 && !latest.empty(); }));
  cv.wait_for(lock, 200ms);  // nothing more may come
  ASSERT_EQ(latest.size(), 1u);
  EXPECT_EQ(latest[0], 1004);
  EXPECT_EQ(superseded[0], 4u);
  EXPECT_EQ(sub_latest->superseded(), 4u);
  EXPECT_EQ(sub_latest->received(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(every[i], 1000 + i);
    EXPECT_EQ(fresh[i], 1000 + i);
  }
  EXPECT_EQ(sub_fresh->superseded(), 0u);
}

TEST(Runtime, LatchedTopicReachesLateJoiner) {
  auto participant = test::test_participant(test::test_domain(100, 100), "flexstereo");
  core::Context a("a", "/flexstereo_test", participant, ConfigNode());
  auto pub = a.create_publisher<msg::BaselinePrior>("prior", "latched");
  msg::BaselinePrior prior;
  prior.num_samples(42);
  pub->publish(prior);
  std::promise<uint32_t> got;
  core::Context b("b", "/flexstereo_test", participant, ConfigNode());
  auto sub = b.create_subscription<msg::BaselinePrior>(
      "prior", "latched",
      [&](const msg::BaselinePrior& p, const core::MessageInfo&) { got.set_value(p.num_samples()); });
  auto f = got.get_future();
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), 42u);
}

TEST(Runtime, RemapParameterRenamesTopic) {
  auto participant = test::test_participant(test::test_domain(100, 100), "flexstereo");
  const ConfigNode params = ConfigNode::from_node(YAML::Load("remap: {imu: /other/imu}"), "inline");
  core::Context c("c", "/flexstereo_test", participant, params);
  EXPECT_EQ(c.topic("imu"), "/other/imu");
  EXPECT_EQ(c.topic("depth"), "/flexstereo_test/depth");
  EXPECT_THROW(c.topic("bad//name"), std::invalid_argument);
}

TEST(Runtime, FramesCarryTheNamespaceOrTheGivenPrefix) {
  EXPECT_EQ(core::Frames::make("/flexstereo").cam1(), "flexstereo/c1_optical_frame");
  EXPECT_EQ(core::Frames::make("/").rig1(), "i1");
  const std::string wing = "left_wing", bare = "";
  EXPECT_EQ(core::Frames::make("/flexstereo", &wing).rect1(), "left_wing/c1_rect");
  EXPECT_EQ(core::Frames::make("/flexstereo", &bare).base(), "base_link");
  const std::string bad = "/abs";
  EXPECT_THROW(core::Frames::make("/flexstereo", &bad), std::invalid_argument);
  auto participant = test::test_participant(test::test_domain(100, 100), "flexstereo");
  core::Context c("c", "/uav7", participant, ConfigNode());
  EXPECT_EQ(c.frames().rig2(), "uav7/i2");
}

// use_sim_time: the node's stamps follow /clock (0 before the first sample, as in ROS 2); without it,
// the wall clock.
TEST(Runtime, SimTimeFollowsClock) {
  auto participant = test::test_participant(test::test_domain(100, 100), "flexstereo");
  core::Context wall("wall", "/flexstereo_test", participant, ConfigNode());
  const int64_t before = core::Context::now_ns();
  EXPECT_GE(wall.ros_now_ns(), before);
  core::Context sim("sim", "/flexstereo_test", participant, ConfigNode(), /*default_use_sim_time=*/true);
  ASSERT_TRUE(sim.use_sim_time());
  EXPECT_EQ(sim.ros_now_ns(), 0);
  core::Context src("src", "/flexstereo_test", participant, ConfigNode());
  auto clock = src.create_publisher<msg::Clock>("/clock", "clock");
  msg::Clock m;
  m.clock(msg::to_time(42'500'000'000LL));
  for (int i = 0; i < 200 && sim.ros_now_ns() != 42'500'000'000LL; ++i) {
    clock->publish(m);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(sim.ros_now_ns(), 42'500'000'000LL);
  // The parameter overrides the launch file's default.
  const ConfigNode off = ConfigNode::from_node(YAML::Load("use_sim_time: false"), "inline");
  core::Context own("own", "/flexstereo_test", participant, off, true);
  EXPECT_FALSE(own.use_sim_time());
}

TEST(Stamps, TimeConversionRoundTrips) {
  for (int64_t t : {int64_t(0), int64_t(1), int64_t(1999999999), int64_t(-1), int64_t(1700000000123456789)}) {
    EXPECT_EQ(msg::to_ns(msg::to_time(t)), t);
    EXPECT_LT(msg::to_time(t).nanosec(), 1000000000u);
  }
}

TEST(Runtime, RosDiscoveryInfoListsNodesAndEndpoints) {
  namespace dds = eprosima::fastdds::dds;
  auto participant = test::test_participant(test::test_domain(100, 100), "graph_test");
  auto ctx = std::make_unique<core::Context>("talker", "/flexstereo_test", participant, ConfigNode());
  auto pub = ctx->create_publisher<msg::Imu>("imu", "state");
  auto sub = ctx->create_subscription<msg::Imu>("other", "state", [](const msg::Imu&, const core::MessageInfo&) {});

  // A plain DDS reader, as rmw (or `ros2 node list`) would read it: reliable + transient local.
  auto reader_side = test::test_participant(test::test_domain(100, 100), "graph_reader");
  dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  rq.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  rq.history().depth = 10;
  dds::DataReader* reader = reader_side->dds_subscriber()->create_datareader(
      reader_side->topic<msg::ParticipantEntitiesInfo>("ros_discovery_info"), rq);
  ASSERT_NE(reader, nullptr);
  EXPECT_EQ(reader->get_topicdescription()->get_type_name(), "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_");

  bool found = false;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!found && std::chrono::steady_clock::now() < deadline) {
    msg::ParticipantEntitiesInfo info;
    dds::SampleInfo si;
    while (reader->take_next_sample(&info, &si) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!si.valid_data) continue;
      for (const auto& n : info.node_entities_info_seq()) {
        if (std::string(n.node_name().c_str()) == "talker" && std::string(n.node_namespace().c_str()) == "/flexstereo_test" &&
            n.writer_gid_seq().size() == 1 && n.reader_gid_seq().size() == 1) {
          found = true;
          // The writer's GID is its GUID: same 12-byte prefix as the participant's.
          for (size_t i = 0; i < 12; ++i) EXPECT_EQ(n.writer_gid_seq()[0].data()[i], info.gid().data()[i]);
        }
      }
    }
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(found) << "talker with one reader and one writer not seen on ros_discovery_info";
  reader_side->dds_subscriber()->delete_datareader(reader);
}

TEST(RawTopic, TypeNamesMapBothWays) {
  EXPECT_EQ(core::ros_type_from_dds("sensor_msgs::msg::dds_::Imu_"), "sensor_msgs/msg/Imu");
  EXPECT_EQ(core::ros_type_from_dds("example_interfaces::srv::dds_::AddTwoInts_Request_"),
            "example_interfaces/srv/AddTwoInts_Request");
  EXPECT_EQ(core::ros_type_from_dds("Imu"), "");
  EXPECT_EQ(core::ros_type_from_dds("a::b::c::dds_::X_"), "");
  EXPECT_TRUE(core::has_raw_type_support("flexstereo_msgs/msg/BaselineEstimate"));
  EXPECT_FALSE(core::has_raw_type_support("std_msgs/msg/Nope"));
}

// A raw publisher of CDR bytes and a raw subscription see the same payload; bad bytes are refused; the
// topic graph lists both local endpoints and, from a second participant, the remote writer.
TEST(RawTopic, CdrRoundTripAndTopicGraph) {
  auto pa = test::test_participant(test::test_domain(100, 100), "raw_a");
  auto pb = test::test_participant(test::test_domain(100, 100), "raw_b");
  core::Context a("a", "/raw_test", pa, ConfigNode());
  core::Context b("b", "/raw_test", pb, ConfigNode());

  std::promise<std::vector<uint8_t>> got;
  auto sub = core::create_raw_subscription(b, "sensor_msgs/msg/Imu", "imu", "state",
                                           [&](const uint8_t* d, std::size_t n, const core::MessageInfo&) {
                                             static bool once = false;
                                             if (!once) got.set_value(std::vector<uint8_t>(d, d + n));
                                             once = true;
                                           });
  auto pub = core::create_raw_publisher(a, "sensor_msgs/msg/Imu", "imu", "state");
  ASSERT_TRUE(pub->base().wait_for_matched(1, 5s));

  msg::Imu imu;
  imu.header().frame_id("imu1");
  imu.angular_velocity().z(0.25);
  core::TypeSupportOf<msg::Imu>::type ts;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(ts.getSerializedSizeProvider(&imu)());
  ASSERT_TRUE(ts.serialize(&imu, &payload));
  const std::vector<uint8_t> sent(payload.data, payload.data + payload.length);

  const std::vector<uint8_t> garbage = {0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f};
  EXPECT_THROW(pub->publish(garbage.data(), garbage.size()), std::invalid_argument);
  ASSERT_TRUE(pub->publish(sent.data(), sent.size()));
  auto f = got.get_future();
  ASSERT_EQ(f.wait_for(5s), std::future_status::ready);
  EXPECT_EQ(f.get(), sent);

  // b sees a's writer (remote) and its own reader (local), with ROS names.
  bool remote_writer = false, local_reader = false;
  for (int i = 0; i < 50 && !(remote_writer && local_reader); ++i, std::this_thread::sleep_for(100ms)) {
    for (const auto& e : pb->topic_graph().endpoints()) {
      if (e.ros_topic != "/raw_test/imu" || e.ros_type != "sensor_msgs/msg/Imu") continue;
      remote_writer |= e.writer && !e.local;
      local_reader |= !e.writer && e.local;
    }
  }
  EXPECT_TRUE(remote_writer);
  EXPECT_TRUE(local_reader);
}

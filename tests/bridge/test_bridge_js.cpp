// The reference Foxglove client (Node.js: @foxglove/ws-protocol + ws) against the foxglove_bridge
// component: a second participant on the test's own domain publishes a BaselineEstimate (reliable) and
// an Image (best effort); the client subscribes and decodes both with @foxglove/rosmsg2-serialization
// from the ros2msg schema the bridge advertised. npm install runs at test time; offline -> skip.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo_msgs/ros2msg_schemas.hpp"
#include "bridge_test_env.hpp"
#include "node_package.hpp"

namespace flexstereo::bridge {
void register_bridge_components();
}

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {

msg::BaselineEstimate estimate(int i) {
  msg::BaselineEstimate e;
  e.header().stamp(msg::to_time(1'700'000'000'000'000'000 + i));
  e.header().frame_id("c1");
  e.pose_i1_i2().pose().position().y(-3.0);
  e.pose_i1_i2().pose().position().z(0.0134);
  e.pose_i1_i2().pose().orientation().w(1.0);
  e.pose_i1_i2().covariance()[0] = 2.5e-7;
  e.status(1);
  e.sources(1 | 2);
  e.mode("full");
  e.resets(i);
  return e;
}

msg::Image image() {
  msg::Image m;
  m.header().frame_id("c1");
  m.height(240);
  m.width(320);
  m.encoding("rgb8");
  m.step(320 * 3);
  std::vector<uint8_t> d(240 * 320 * 3);
  for (std::size_t k = 0; k < d.size(); ++k) d[k] = uint8_t(k % 251);
  m.data(d);
  return m;
}

}  // namespace

class FoxgloveBridgeJs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pkg_ = test::install_node_package(FLEXSTEREO_BRIDGE_JS_DIR, FLEXSTEREO_BRIDGE_JS_WORK,
                                      {"package.json", "package-lock.json", "foxglove_client.mjs", "parse_schemas.mjs"},
                                      "@foxglove/ws-protocol");
  }
  void SetUp() override {
    if (!pkg_.installed) GTEST_SKIP() << "npm install failed (offline?); npm said:\n" << pkg_.log;
  }
  static inline test::NodePackage pkg_;
};

// Every type the bridge can advertise: its schema parses as Foxglove parses it.
TEST_F(FoxgloveBridgeJs, EveryBridgeableSchemaParsesWithFoxgloveRosmsg) {
  nlohmann::json schemas;
  for (const auto& t : core::raw_topic_types())
    if (const char* s = flexstereo_msgs::ros2msg_schema(t)) schemas[t] = s;
  ASSERT_GE(schemas.size(), 10u);
  const std::string path = ::testing::TempDir() + "bridge_schemas_" + std::to_string(::getpid()) + ".json";
  std::ofstream(path) << schemas.dump();
  int rc = 0;
  const std::string out = test::run_command("node '" + std::string(FLEXSTEREO_BRIDGE_JS_WORK) + "/parse_schemas.mjs' '" +
                                                path + "' 2>&1", &rc);
  std::remove(path.c_str());
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j.size(), schemas.size());
  for (const auto& [type, result] : j.items()) EXPECT_EQ(result, "ok") << type;
}

TEST_F(FoxgloveBridgeJs, ReferenceClientDecodesEstimateAndImageWithAdvertisedSchemas) {

  const int domain = flexstereo::test::test_domain(150, 40);
  const uint16_t port = bridge::test::free_port();
  auto bridge_dds = flexstereo::test::test_participant(domain, "bridge_test");
  auto talker_dds = flexstereo::test::test_participant(domain, "talker_test");
  bridge::register_bridge_components();
  core::Context bridge_ctx("foxglove_bridge", "/bridge_test", bridge_dds,
                           bridge::test::bridge_params(port, "max_rate_hz: {'.*image.*': 5.0}\n"));
  auto bridge = core::ComponentRegistry::instance().create("foxglove_bridge", bridge_ctx);

  core::Context talker("talker", "/bridge_test", talker_dds, ConfigNode());
  auto est_pub = talker.create_publisher<msg::BaselineEstimate>("estimate", "state");
  auto img_pub = talker.create_publisher<msg::Image>("camera/image", "image");
  std::atomic<bool> stop{false};
  std::thread pub([&] {
    const auto img = image();
    for (int i = 0; !stop; ++i) {
      est_pub->publish(estimate(i));
      if (i % 5 == 0) img_pub->publish(img);
      std::this_thread::sleep_for(20ms);
    }
  });

  int rc = 0;
  const std::string out = test::run_command("node '" + std::string(FLEXSTEREO_BRIDGE_JS_WORK) +
                                                "/foxglove_client.mjs' ws://127.0.0.1:" + std::to_string(port) +
                                                " /bridge_test/estimate /bridge_test/camera/image",
                                            &rc);
  stop = true;
  pub.join();
  bridge_ctx.stop();
  bridge.reset();
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["subprotocol"], "foxglove.websocket.v1");
  EXPECT_EQ(j["serverInfo"]["metadata"]["ROS_DISTRO"], "jazzy");
  for (const auto& [topic, type] : {std::pair<std::string, std::string>{"/bridge_test/estimate", "flexstereo_msgs/msg/BaselineEstimate"},
                                    {"/bridge_test/camera/image", "sensor_msgs/msg/Image"}}) {
    SCOPED_TRACE(topic);
    const auto& c = j["channels"][topic];
    EXPECT_EQ(c["encoding"], "cdr");
    EXPECT_EQ(c["schemaName"], type);
    EXPECT_EQ(c["schemaEncoding"], "ros2msg");
    EXPECT_GT(std::stoull(j["timestamps"][topic].get<std::string>()), 0u);
  }
  const auto& e = j["messages"]["/bridge_test/estimate"];
  EXPECT_EQ(e["header"]["frame_id"], "c1");
  EXPECT_EQ(e["header"]["stamp"]["sec"], 1'700'000'000);
  EXPECT_DOUBLE_EQ(e["pose_i1_i2"]["pose"]["position"]["y"].get<double>(), -3.0);
  EXPECT_DOUBLE_EQ(e["pose_i1_i2"]["pose"]["position"]["z"].get<double>(), 0.0134);
  EXPECT_DOUBLE_EQ(e["pose_i1_i2"]["covariance"][0].get<double>(), 2.5e-7);
  EXPECT_EQ(e["pose_i1_i2"]["covariance"].size(), 36u);
  EXPECT_EQ(e["status"], 1);
  EXPECT_EQ(e["sources"], 3);
  EXPECT_EQ(e["mode"], "full");
  const double lag_s = (double(core::Context::now_ns()) -
                        double(std::stoull(j["timestamps"]["/bridge_test/estimate"].get<std::string>()))) * 1e-9;
  EXPECT_TRUE(lag_s > 0 && lag_s < 60) << "frame timestamp = the writer's source timestamp (wall clock); lag " << lag_s;

  const auto& im = j["messages"]["/bridge_test/camera/image"];
  const auto want = image();
  EXPECT_EQ(im["height"], 240);
  EXPECT_EQ(im["width"], 320);
  EXPECT_EQ(im["encoding"], "rgb8");
  EXPECT_EQ(im["step"], 960);
  EXPECT_EQ(im["data"]["length"], want.data().size());
  uint64_t sum = 0;
  for (uint8_t b : want.data()) sum += b;
  EXPECT_EQ(im["data"]["sum"].get<uint64_t>(), sum);
  EXPECT_EQ(im["data"]["head"], nlohmann::json::array({0, 1, 2, 3, 4, 5, 6, 7}));
}

// use_sim_time: the bridge advertises `time` and forwards /clock; message frames carry that time too.
TEST_F(FoxgloveBridgeJs, SimTimeBridgeSendsClockAsTime) {
  const int domain = flexstereo::test::test_domain(150, 40);
  const uint16_t port = bridge::test::free_port();
  auto bridge_dds = flexstereo::test::test_participant(domain, "bridge_test");
  auto talker_dds = flexstereo::test::test_participant(domain, "talker_test");
  bridge::register_bridge_components();
  core::Context bridge_ctx("foxglove_bridge", "/bridge_test", bridge_dds, bridge::test::bridge_params(port),
                           /*default_use_sim_time=*/true);
  auto bridge = core::ComponentRegistry::instance().create("foxglove_bridge", bridge_ctx);
  core::Context talker("talker", "/bridge_test", talker_dds, ConfigNode());
  auto clock_pub = talker.create_publisher<msg::Clock>("/clock", "clock");
  auto est_pub = talker.create_publisher<msg::BaselineEstimate>("estimate", "state");
  constexpr int64_t kT0 = 12'000'000'000;  // a replay 12 s into its flight (1970)
  std::atomic<bool> stop{false};
  std::thread pub([&] {
    for (int i = 0; !stop; ++i) {
      msg::Clock c;
      c.clock(msg::to_time(kT0 + i * 10'000'000LL));
      clock_pub->publish(c);
      if (i > 20) est_pub->publish(estimate(i));
      std::this_thread::sleep_for(10ms);
    }
  });
  int rc = 0;
  const std::string out = test::run_command("node '" + std::string(FLEXSTEREO_BRIDGE_JS_WORK) +
                                                "/foxglove_client.mjs' ws://127.0.0.1:" + std::to_string(port) +
                                                " /bridge_test/estimate",
                                            &rc);
  stop = true;
  pub.join();
  bridge_ctx.stop();
  bridge.reset();
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  EXPECT_EQ(j["serverInfo"]["capabilities"], nlohmann::json::array({"time"}));
  ASSERT_GT(j["times"].size(), 0u) << out;
  uint64_t last = 0;
  for (const auto& t : j["times"]) {
    const uint64_t ns = std::stoull(t.get<std::string>());
    EXPECT_GE(ns, uint64_t(kT0));
    EXPECT_LT(ns, uint64_t(kT0 + 600'000'000'000LL));
    EXPECT_GE(ns, last);
    last = ns;
  }
  const uint64_t frame_t = std::stoull(j["timestamps"]["/bridge_test/estimate"].get<std::string>());
  EXPECT_GE(frame_t, uint64_t(kT0)) << "frames carry the /clock time, not the wall clock";
  EXPECT_LT(frame_t, uint64_t(kT0 + 600'000'000'000LL));
}

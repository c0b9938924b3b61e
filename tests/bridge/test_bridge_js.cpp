// The reference Foxglove client (Node.js: @foxglove/ws-protocol + ws) against the foxglove_bridge
// component: a second participant on the test's own domain publishes a BaselineEstimate (reliable) and
// an Image (best effort); the client subscribes and decodes both with @foxglove/rosmsg2-serialization
// from the ros2msg schema the bridge advertised. npm install runs at test time; offline -> skip.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <future>
#include <mutex>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/messages.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/raw_topic.hpp"
#include "flexstereo/core/services.hpp"
#include "flexstereo/filter/components.hpp"
#include "flexstereo/vision/components.hpp"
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

/// A 200 Hz stage publishing estimates from `talker`, received in the bridge's own process (`listener`):
/// what a flood from outside must not slow down.
class EstimateStream {
 public:
  EstimateStream(core::Context& talker, core::Context& listener)
      : pub_(talker.create_publisher<msg::BaselineEstimate>("estimate", "state")),
        sub_(listener.create_subscription<msg::BaselineEstimate>(
            "estimate", "state", [this](const msg::BaselineEstimate&, const core::MessageInfo&) { ++received_; })),
        thread_([this] {
          const auto t0 = std::chrono::steady_clock::now();
          for (int i = 0; !stop_; ++i) {
            pub_->publish(estimate(i));
            std::this_thread::sleep_until(t0 + i * 5ms);
          }
        }) {}
  ~EstimateStream() { stop(); }
  /// The receiving rate over the next `w` [Hz].
  double rate_over(std::chrono::milliseconds w) {
    const int n0 = received_;
    std::this_thread::sleep_for(w);
    return double(received_ - n0) / (w.count() * 1e-3);
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::unique_ptr<core::Publisher<msg::BaselineEstimate>> pub_;
  std::atomic<int> received_{0};
  std::unique_ptr<core::Subscription<msg::BaselineEstimate>> sub_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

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

/// The foxglove_bridge component on its own participant of a fresh test domain, and a second participant
/// (`peer_dds`) for the test's own talkers and listeners.
/// `node 'WORK/script' ` (the installed Node.js package of this test; arguments follow).
std::string node(const std::string& script) {
  return "node '" + std::string(FLEXSTEREO_BRIDGE_JS_WORK) + "/" + script + "' ";
}

struct BridgeRun {
  const int domain = flexstereo::test::test_domain(150, 40);
  const uint16_t port = bridge::test::free_port();
  std::shared_ptr<core::Participant> bridge_dds = flexstereo::test::test_participant(domain, "bridge_test");
  std::shared_ptr<core::Participant> peer_dds = flexstereo::test::test_participant(domain, "peer_test");
  std::unique_ptr<core::Context> ctx;
  std::unique_ptr<core::Component> component;
  explicit BridgeRun(const std::string& extra_params = "", bool use_sim_time = false) {
    bridge::register_bridge_components();
    ctx = std::make_unique<core::Context>("foxglove_bridge", "/bridge_test", bridge_dds,
                                          bridge::test::bridge_params(port, extra_params), use_sim_time);
    component = core::ComponentRegistry::instance().create("foxglove_bridge", *ctx);
  }
  ~BridgeRun() { stop(); }
  void stop() {
    if (ctx) ctx->stop();
    component.reset();
  }
};

/// The real baseline_filter component (imu_prior, the rig of `rig_dir`) beside the bridge, on the peer
/// participant: what the bridge's service calls reach.
struct RealFilter {
  core::Context ctx;
  std::unique_ptr<core::Component> component;
  RealFilter(BridgeRun& b, const std::string& rig_dir)
      : ctx("filter", "/bridge_test", b.peer_dds,
            ConfigNode::load_string("mode: imu_prior\n" + bridge::test::rig_params(rig_dir), "filter params")) {
    filter::register_filter_components();
    component = core::ComponentRegistry::instance().create("baseline_filter", ctx);
  }
};

}  // namespace

class FoxgloveBridgeJs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pkg_ = test::install_node_package(FLEXSTEREO_BRIDGE_JS_DIR, FLEXSTEREO_BRIDGE_JS_WORK,
                                      {"package.json", "package-lock.json", "foxglove_client.mjs", "parse_schemas.mjs", "secure_client.mjs"},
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
  const std::string out = test::run_command(node("parse_schemas.mjs") + "'" +
                                                path + "' 2>&1", &rc);
  std::remove(path.c_str());
  ASSERT_EQ(rc, 0) << out;
  const auto j = nlohmann::json::parse(out);
  ASSERT_EQ(j.size(), schemas.size());
  for (const auto& [type, result] : j.items()) EXPECT_EQ(result, "ok") << type;
}

TEST_F(FoxgloveBridgeJs, ReferenceClientDecodesEstimateAndImageWithAdvertisedSchemas) {

  BridgeRun b("max_rate_hz: {'.*image.*': 5.0}\n");
  const uint16_t port = b.port;
  core::Context talker("talker", "/bridge_test", b.peer_dds, ConfigNode());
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
  const std::string out = test::run_command(node("foxglove_client.mjs") + "ws://127.0.0.1:" + std::to_string(port) +
                                                " /bridge_test/estimate /bridge_test/camera/image",
                                            &rc);
  stop = true;
  pub.join();
  b.stop();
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
  BridgeRun b("", /*use_sim_time=*/true);
  const uint16_t port = b.port;
  core::Context talker("talker", "/bridge_test", b.peer_dds, ConfigNode());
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
  const std::string out = test::run_command(node("foxglove_client.mjs") + "ws://127.0.0.1:" + std::to_string(port) +
                                                " /bridge_test/estimate",
                                            &rc);
  stop = true;
  pub.join();
  b.stop();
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

namespace {

/// A throw-away server identity for 127.0.0.1 (self-signed: the client trusts exactly this certificate)
/// and a 32-character token, in the test's temporary directory.
struct SecureFiles {
  std::string dir, cert, key, token;
  SecureFiles() {
    dir = ::testing::TempDir() + "bridge_tls_" + std::to_string(::getpid());
    std::filesystem::create_directories(dir);
    cert = dir + "/cert.pem";
    key = dir + "/key.pem";
    token = dir + "/token";
    int rc = 0;
    const std::string out = test::run_command(
        "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 -addext subjectAltName=IP:127.0.0.1 "
        "-keyout '" + key + "' -out '" + cert + "' 2>&1", &rc);
    EXPECT_EQ(rc, 0) << out;
    std::ofstream(token) << "flexstereo-test-token-0123456789abcdef\n";
  }
  ~SecureFiles() { std::filesystem::remove_all(dir); }
  /// TLS + token, and by default clientPublish on /bridge_test/cmd.
  std::string params(const std::string& capabilities =
                         "capabilities: [clientPublish]\nclient_topic_whitelist: ['/bridge_test/cmd']\n") const {
    return "tls: true\ncertfile: " + cert + "\nkeyfile: " + key + "\nauth_token_file: " + token + "\n" + capabilities;
  }
};

/// Lower-case hex of bytes, as secure_client.mjs takes payloads.
std::string hex(const std::vector<uint8_t>& bytes) {
  std::string out;
  for (uint8_t c : bytes) {
    char b[3];
    std::snprintf(b, sizeof b, "%02x", c);
    out += b;
  }
  return out;
}

/// The message's CDR (with its encapsulation), in hex.
template <class MsgT>
std::string hex_cdr(const MsgT& m) {
  return hex(core::encode_cdr(m));
}

/// `node secure_client.mjs ARGS` (rc 0 expected), its JSON output.
nlohmann::json run_secure_client(const std::string& args) {
  int rc = 0;
  const std::string out = test::run_command(node("secure_client.mjs") + args, &rc);
  EXPECT_EQ(rc, 0) << out;
  return nlohmann::json::parse(out);
}

/// The URL with the test token and the trusted certificate: secure_client.mjs's first two arguments.
std::string authed(uint16_t port, const SecureFiles& files) {
  return "'wss://127.0.0.1:" + std::to_string(port) + "/?token=flexstereo-test-token-0123456789abcdef' '" + files.cert + "' ";
}

}  // namespace

// Acting capabilities are locked: they need TLS and an authenticated client, and only allowlisted
// topics can be published.
TEST(FoxgloveBridgeLocks, ActingCapabilitiesWithoutTlsOrAuthenticationAreRefusedAtStart) {
  auto dds = flexstereo::test::test_participant(flexstereo::test::test_domain(150, 40), "bridge_test");
  bridge::register_bridge_components();
  const uint16_t port = bridge::test::free_port();
  for (const std::string extra : {"capabilities: [clientPublish]\nclient_topic_whitelist: ['/x']\n",
                                  "capabilities: [clientPublish]\n",
                                  "capabilities: [services]\nservice_whitelist: ['/x']\n",
                                  "capabilities: [services]\n",
                                  "capabilities: [parameters]\nparam_whitelist: ['/x']\n",
                                  "capabilities: [parameters]\n",
                                  "capabilities: [parametersSubscribe]\n"}) {
    core::Context ctx("foxglove_bridge", "/bridge_test", dds, bridge::test::bridge_params(port, extra));
    try {
      auto b = core::ComponentRegistry::instance().create("foxglove_bridge", ctx);
      ADD_FAILURE() << "started with " << extra;
    } catch (const std::exception& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("TLS") != std::string::npos || what.find("_whitelist") != std::string::npos) << what;
    }
  }
}

TEST_F(FoxgloveBridgeJs, SecureBridgeRefusesUnauthenticatedClientsAndPublishesOnlyAllowlistedTopics) {
  const SecureFiles files;
  BridgeRun b(files.params());
  const uint16_t port = b.port;
  core::Context listener("listener", "/bridge_test", b.peer_dds, ConfigNode());
  std::atomic<int> cmd{0}, other{0};
  std::string got_frame;
  std::mutex m;
  auto cmd_sub = listener.create_subscription<msg::TransformStamped>("cmd", "state", [&](const msg::TransformStamped& t, const core::MessageInfo&) {
    std::lock_guard<std::mutex> l(m);
    got_frame = t.child_frame_id();
    ++cmd;
  });
  auto other_sub = listener.create_subscription<msg::TransformStamped>(
      "other", "state", [&](const msg::TransformStamped&, const core::MessageInfo&) { ++other; });

  const std::string wss = "wss://127.0.0.1:" + std::to_string(port) + "/";
  auto run = run_secure_client;
  // No token, a wrong token, plain ws:// on the TLS port: nothing.
  for (const std::string& url : {wss, wss + "?token=flexstereo-test-token-0123456789abcdeX"}) {
    SCOPED_TRACE(url);
    const auto j = run("'" + url + "' '" + files.cert + "' connect");
    EXPECT_EQ(j.value("error", ""), "HTTP 401");
    EXPECT_TRUE(j["serverInfo"].is_null());
  }
  const auto plain = run("'ws://127.0.0.1:" + std::to_string(port) + "/?token=x' - connect");
  EXPECT_TRUE(plain["serverInfo"].is_null());
  EXPECT_TRUE(plain.contains("error"));

  msg::TransformStamped t;
  t.child_frame_id("reset-please");
  const std::string hex = hex_cdr(t);
  const std::string creds = authed(port, files);
  // Authenticated, but a topic off the allowlist: refused with a status, nothing reaches DDS.
  const auto refused = run(creds + "publish /bridge_test/other geometry_msgs/msg/TransformStamped " + hex + " 5 0");
  ASSERT_FALSE(refused["serverInfo"].is_null()) << refused.dump();
  EXPECT_EQ(refused["serverInfo"]["capabilities"], nlohmann::json::array({"clientPublish"}));
  EXPECT_EQ(refused["serverInfo"]["supportedEncodings"], nlohmann::json::array({"cdr"}));
  ASSERT_FALSE(refused["statuses"].empty());
  EXPECT_NE(refused["statuses"][0]["message"].get<std::string>().find("not in the client_topic_whitelist"), std::string::npos);
  // Authenticated and allowlisted: every message arrives on DDS, as sent.
  const auto ok = run(creds + "publish /bridge_test/cmd geometry_msgs/msg/TransformStamped " + hex + " 5 0");
  EXPECT_EQ(ok["sent"], 5);
  for (int k = 0; k < 200 && cmd < 5; ++k) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(cmd.load(), 5);
  EXPECT_EQ(other.load(), 0);
  {
    std::lock_guard<std::mutex> l(m);
    EXPECT_EQ(got_frame, "reset-please");
  }
  b.stop();
  listener.stop();
}

// Capability services, locked like clientPublish: an authenticated client sees only the allowlisted
// services and calls them with CDR the DDS server answers — here the Foxglove Service Call panel
// resetting the real baseline_filter component to its prior; the connection graph shows who serves and
// publishes what.
TEST_F(FoxgloveBridgeJs, SecureBridgeResetsTheFilterThroughAnAllowlistedServiceAndShowsTheGraph) {
  const SecureFiles files;
  BridgeRun b(files.params("capabilities: [services, connectionGraph]\nservice_whitelist: ['/bridge_test/.*/reset']\n"));
  RealFilter filter_stage(b, files.dir);
  core::Context other_ctx("other", "/bridge_test", b.peer_dds, ConfigNode());
  std::atomic<int> others{0};
  using TriggerReq = std_srvs::srv::dds_::Trigger_Request_;
  using TriggerRes = std_srvs::srv::dds_::Trigger_Response_;
  auto other = other_ctx.create_service<srv::Trigger>("~/shutdown", [&](const TriggerReq&, TriggerRes& res) {
    ++others;
    res.success(true);
  });
  auto est = other_ctx.create_publisher<msg::BaselineEstimate>("estimate", "state");
  const std::string req = hex_cdr(TriggerReq());
  const std::string creds = authed(b.port, files);
  auto run = run_secure_client;
  // Without the token, or with a wrong one, the call never reaches the filter: the resets below are its
  // first two.
  const std::string wss = "wss://127.0.0.1:" + std::to_string(b.port) + "/";
  for (const std::string& url : {wss, wss + "?token=flexstereo-test-token-0123456789abcdeX"}) {
    const auto j = run("'" + url + "' '" + files.cert + "' call /bridge_test/filter/reset " + req);
    EXPECT_EQ(j.value("error", ""), "HTTP 401") << j.dump();
    EXPECT_FALSE(j.contains("response"));
  }
  for (int k = 1; k <= 2; ++k) {
    const auto j = run(creds + "call /bridge_test/filter/reset " + req);
    ASSERT_TRUE(j.contains("response")) << j.dump();
    EXPECT_EQ(j["serverInfo"]["capabilities"], nlohmann::json::array({"services", "connectionGraph"}));
    EXPECT_EQ(j["services"], nlohmann::json::array({"/bridge_test/filter/reset"})) << "the allowlist: no /shutdown";
    EXPECT_EQ(j["response"]["callId"], 7);
    EXPECT_EQ(j["response"]["message"]["success"], true) << j.dump();
    const std::string said = j["response"]["message"]["message"];  // decoded with the advertised schema
    EXPECT_NE(said.find("filter reset to the prior (requested reset #" + std::to_string(k)), std::string::npos) << said;
  }
  // An id that was never advertised, and the advertised one in another encoding: refused by the bridge,
  // nothing reaches DDS (the next reset is the filter's third).
  auto failure = run(creds + "callid 999 cdr " + req);
  EXPECT_NE(failure["failure"].value("message", "").find("unknown service id 999"), std::string::npos) << failure.dump();
  failure = run(creds + "callid 1 json 7b7d");
  EXPECT_NE(failure["failure"].value("message", "").find("only cdr"), std::string::npos) << failure.dump();
  const auto third = run(creds + "call /bridge_test/filter/reset " + req);
  EXPECT_NE(third["response"]["message"]["message"].get<std::string>().find("requested reset #3"), std::string::npos) << third.dump();
  EXPECT_EQ(others.load(), 0);
  const auto g = run(creds + "graph");
  ASSERT_TRUE(g.contains("graph")) << g.dump();
  bool served = false, published = false;
  for (const auto& s : g["graph"]["advertisedServices"])
    served = served || (s["name"] == "/bridge_test/filter/reset" && s["providerIds"] == nlohmann::json::array({"peer_test"}));
  for (const auto& t : g["graph"]["publishedTopics"])
    published = published || (t["name"] == "/bridge_test/estimate" && t["publisherIds"] == nlohmann::json::array({"peer_test"}));
  EXPECT_TRUE(served) << g.dump();
  EXPECT_TRUE(published) << g.dump();
  bool filter_publishes = false;  // the stage's own output, from discovery
  for (const auto& t : g["graph"]["publishedTopics"]) filter_publishes = filter_publishes || t["name"] == "/bridge_test/baseline";
  EXPECT_TRUE(filter_publishes) << g.dump();
  b.stop();
  filter_stage.ctx.stop();
  other_ctx.stop();
}

// Capability parameters, locked and allowlisted: a client reads and sets a node's live parameters by
// foxglove_bridge's `/node/name.parameter` names; a refused value and a name off the allowlist change
// nothing.
TEST_F(FoxgloveBridgeJs, SecureBridgeGetsAndSetsAllowlistedParameters) {
  const SecureFiles files;
  BridgeRun b(files.params("capabilities: [parameters]\nparam_whitelist: ['/bridge_test/depth\\.matcher\\..*']\n"));
  core::Context depth("depth", "/bridge_test", b.peer_dds, ConfigNode());
  std::atomic<int64_t> uniqueness{50};
  auto params = std::make_unique<core::ParameterServer>(depth);
  params->declare_int("matcher.uniqueness_ratio", 50, "BM uniqueness", core::IntRange{0, 100, 1}, [&](int64_t v) {
    uniqueness = v;
    return std::string();
  });
  params->declare_double("preview_rate_hz", 2.0, "preview rate", core::FloatRange{0.1, 30.0, 0.0}, [](double) { return std::string(); });
  const std::string creds = authed(b.port, files);
  auto run = run_secure_client;
  auto value_of = [](const nlohmann::json& j, const std::string& name) {
    if (!j.is_object() || !j.contains("parameters") || !j["parameters"].contains("parameters")) return nlohmann::json();
    for (const auto& p : j["parameters"]["parameters"])
      if (p["name"] == name) return p["value"];
    return nlohmann::json();
  };
  const std::string name = "/bridge_test/depth.matcher.uniqueness_ratio";
  // The graph is polled: wait until the bridge reaches the node's parameter services.
  nlohmann::json all;
  for (int k = 0; k < 50 && value_of(all, name).is_null(); ++k) {
    all = run(creds + "get ''");
    if (value_of(all, name).is_null()) std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(all["serverInfo"]["capabilities"], nlohmann::json::array({"parameters"})) << "no parametersSubscribe unless named";
  EXPECT_EQ(value_of(all, name), 50) << all.dump();
  EXPECT_TRUE(value_of(all, "/bridge_test/depth.preview_rate_hz").is_null()) << "off the allowlist: not shown";
  const auto set = run(creds + "set '[{\"name\": \"" + name + "\", \"value\": 20}]'");
  EXPECT_EQ(value_of(set, name), 20) << set.dump();
  EXPECT_EQ(uniqueness.load(), 20);
  const auto out_of_range = run(creds + "set '[{\"name\": \"" + name + "\", \"value\": 500}]'");
  EXPECT_EQ(value_of(out_of_range, name), 20) << "refused by its range: unchanged";
  const auto off = run(creds + "set '[{\"name\": \"/bridge_test/depth.preview_rate_hz\", \"value\": 9.0}]' ");
  EXPECT_FALSE(off["statuses"].empty()) << off.dump();
  EXPECT_EQ(std::get<double>(*params->get("preview_rate_hz")), 2.0);
  b.stop();
  depth.stop();
}

namespace {

/// The value of `name` in a secure_client.mjs answer (null when absent).
nlohmann::json value_in(const nlohmann::json& j, const std::string& name) {
  if (!j.is_object() || !j.contains("parameters") || !j["parameters"].contains("parameters")) return nlohmann::json();
  for (const auto& p : j["parameters"]["parameters"])
    if (p["name"] == name) return p["value"];
  return nlohmann::json();
}

/// The status messages of a secure_client.mjs answer, one string.
std::string statuses(const nlohmann::json& j) {
  std::string out;
  for (const auto& s : j["statuses"]) out += s["message"].get<std::string>() + "\n";
  return out;
}

}  // namespace

// The real vision_pose stage behind the bridge: its live parameters read and set over DDS through the
// allowlist, a value outside the range or one the stage's own checks refuse changes nothing and comes
// back with the stage's reason, and a subscribed client hears of a change made by another tool.
TEST_F(FoxgloveBridgeJs, SecureBridgeSetsLiveVisionParametersWithTheStagesRangeChecks) {
  const SecureFiles files;
  BridgeRun b(files.params("capabilities: [parameters, parametersSubscribe]\nparameter_poll_period_s: 0.2\n"
                           "param_whitelist: ['/bridge_test/vision\\.(gate|quality)\\..*']\n"));
  vision::register_vision_components();
  core::Context vision_ctx("vision", "/bridge_test", b.peer_dds,
                           ConfigNode::load_string(bridge::test::rig_params(files.dir), "vision params"));
  auto vision_component = core::ComponentRegistry::instance().create("vision_pose", vision_ctx);
  const std::string creds = authed(b.port, files);
  auto run = run_secure_client;
  const std::string k = "/bridge_test/vision.gate.k", matches = "/bridge_test/vision.quality.min_matches";
  nlohmann::json all;  // the graph is polled: wait until the bridge reaches the stage's parameter services
  for (int i = 0; i < 50 && value_in(all, k).is_null(); ++i) {
    all = run(creds + "get ''");
    if (value_in(all, k).is_null()) std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(value_in(all, k), 4.0) << all.dump();
  EXPECT_EQ(value_in(all, matches), 40);
  EXPECT_TRUE(value_in(all, "/bridge_test/vision.ransac.max_iterations").is_null()) << "off the allowlist";

  // 3 with the float64 hint, as Foxglove sends a double that has no fraction.
  auto j = run(creds + "set '[{\"name\": \"" + k + "\", \"value\": 3, \"type\": \"float64\"}]'");
  EXPECT_EQ(value_in(j, k), 3.0) << j.dump();
  EXPECT_TRUE(j["statuses"].empty()) << j.dump();
  struct Refusal {
    std::string name, value, reason;
  };
  const std::string float64 = ", \"type\": \"float64\"";  // JSON.stringify writes 500.0 as 500
  for (const Refusal& r : {Refusal{k, "500" + float64, "outside [0.1, 100]"},
                           Refusal{k, "5" + float64, "prior_band_k must be >= gate.k"},  // the stage's own check
                           Refusal{matches, "10", "min_matches must be >= quality.min_inliers"}}) {
    SCOPED_TRACE(r.name + " = " + r.value);
    j = run(creds + "set '[{\"name\": \"" + r.name + "\", \"value\": " + r.value + "}]'");
    EXPECT_EQ(value_in(j, r.name), r.name == k ? nlohmann::json(3.0) : nlohmann::json(40)) << "unchanged: " << j.dump();
    EXPECT_NE(statuses(j).find(r.reason), std::string::npos) << j.dump();
  }

  // Another tool (here this test over DDS, as `ros2 param set` would) changes gate.k: the subscribed
  // client hears of it at the next poll.
  core::Context tool("tool", "/bridge_test", b.peer_dds, ConfigNode());
  auto set = tool.create_client<srv::SetParameters>("/bridge_test/vision/set_parameters");
  ASSERT_TRUE(set->wait_for_service(5s));
  const std::string ready = files.dir + "/updates_ready";
  std::future<nlohmann::json> updates =
      std::async(std::launch::async, [&] { return run(creds + "updates " + k + " 1 '" + ready + "'"); });
  for (int i = 0; i < 300 && !std::filesystem::exists(ready); ++i) std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(std::filesystem::exists(ready)) << "not subscribed";
  std::this_thread::sleep_for(500ms);  // a poll (0.2 s) has seen the value before the change
  rcl_interfaces::srv::dds_::SetParameters_Request_ req;
  msg::Parameter p;
  p.name("gate.k");
  p.value(core::to_msg(core::ParameterValue(2.5)));
  req.parameters({p});
  const auto res = set->call(req, 5s);
  ASSERT_TRUE(res && res->results().size() == 1 && res->results()[0].successful());
  const auto u = updates.get();
  ASSERT_TRUE(u.contains("updates")) << u.dump();
  ASSERT_EQ(u["updates"].size(), 1u) << u.dump();
  EXPECT_EQ(u["updates"][0], nlohmann::json::array({{{"name", k}, {"value", 2.5}, {"type", "float64"}}})) << u.dump();
  // A set through the bridge reaches the other subscribed clients too.
  std::filesystem::remove(ready);
  updates = std::async(std::launch::async, [&] { return run(creds + "updates '' 1 '" + ready + "'"); });
  for (int i = 0; i < 300 && !std::filesystem::exists(ready); ++i) std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(200ms);  // the subscription reached the server
  j = run(creds + "set '[{\"name\": \"" + matches + "\", \"value\": 45}]'");
  EXPECT_EQ(value_in(j, matches), 45) << j.dump();
  const auto u2 = updates.get();
  ASSERT_TRUE(u2.contains("updates")) << u2.dump();
  EXPECT_EQ(u2["updates"][0], nlohmann::json::array({{{"name", matches}, {"value", 45}}})) << u2.dump();
  b.stop();
  tool.stop();
  vision_ctx.stop();
}

// Mutual TLS instead of a token: only a client whose certificate the configured CA signed gets in.
TEST_F(FoxgloveBridgeJs, ClientCertificateAuthenticatesWithoutAToken) {
  const SecureFiles files;
  const std::string ca = files.dir + "/client_ca.pem", ca_key = files.dir + "/client_ca.key";
  const std::string cc = files.dir + "/client.pem", ck = files.dir + "/client.key", csr = files.dir + "/client.csr";
  const std::string stranger = files.dir + "/stranger.pem", stranger_key = files.dir + "/stranger.key";
  int rc = 0;
  const std::string out = test::run_command(
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=ground-ca -keyout '" + ca_key + "' -out '" + ca +
          "' && openssl req -newkey rsa:2048 -nodes -subj /CN=operator -keyout '" + ck + "' -out '" + csr +
          "' && openssl x509 -req -in '" + csr + "' -CA '" + ca + "' -CAkey '" + ca_key + "' -CAcreateserial -days 1 -out '" +
          cc + "' && openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=operator -keyout '" + stranger_key +
          "' -out '" + stranger + "' 2>&1",
      &rc);
  ASSERT_EQ(rc, 0) << out;
  BridgeRun b("tls: true\ncertfile: " + files.cert + "\nkeyfile: " + files.key + "\nclient_ca_file: " + ca +
              "\ncapabilities: [clientPublish]\nclient_topic_whitelist: ['/bridge_test/cmd']\n");
  const uint16_t port = b.port;
  const std::string js = node("secure_client.mjs") + "'wss://127.0.0.1:" +
                         std::to_string(port) + "/' ";
  for (const auto& [creds, admitted] : std::vector<std::pair<std::string, bool>>{
           {files.cert, false}, {files.cert + "," + stranger + "," + stranger_key, false}, {files.cert + "," + cc + "," + ck, true}}) {
    SCOPED_TRACE(creds);
    const auto j = nlohmann::json::parse(test::run_command(js + "'" + creds + "' connect", &rc));
    EXPECT_EQ(!j["serverInfo"].is_null(), admitted) << j.dump();
  }

}

// A client flooding 10 000 publishes per second: the bridge passes at most its rate limit on, and a DDS
// stream in the same process as the bridge keeps its rate.
TEST_F(FoxgloveBridgeJs, ClientFloodIsRateLimitedAndLeavesDdsRatesUnchanged) {
  const SecureFiles files;
  BridgeRun b(files.params());
  const uint16_t port = b.port;
  core::Context talker("talker", "/bridge_test", b.peer_dds, ConfigNode());
  std::atomic<int> cmds{0};
  auto cmd_sub = talker.create_subscription<msg::TransformStamped>(
      "cmd", "state", [&](const msg::TransformStamped&, const core::MessageInfo&) { ++cmds; });
  EstimateStream stream(talker, *b.ctx);
  std::this_thread::sleep_for(500ms);  // matched
  const double before = stream.rate_over(2000ms);
  std::future<nlohmann::json> flood = std::async(std::launch::async, [&] {
    int rc = 0;
    const std::string out = test::run_command(node("secure_client.mjs") + authed(port, files) +
                                                  "publish /bridge_test/cmd geometry_msgs/msg/TransformStamped " +
                                                  hex_cdr(msg::TransformStamped()) + " 30000 10000",
                                              &rc);
    return nlohmann::json::parse(out);
  });
  std::this_thread::sleep_for(500ms);  // the flood is on
  const double during = stream.rate_over(2000ms);
  const auto j = flood.get();
  stream.stop();
  std::cout << "estimate rate before " << before << " Hz, during the flood " << during << " Hz; client sent "
            << j["sent"] << ", bridge published " << cmds.load() << std::endl;
  EXPECT_GE(j["sent"].get<int>(), 20000) << j.dump();
  EXPECT_GT(before, 150.0);
  EXPECT_GT(during, 0.9 * before);
  // 50 Hz sustained + a burst of 20, over the flood's ~3 s (+ its 1 s tail): nowhere near 30 000.
  EXPECT_LE(cmds.load(), 20 + 50 * 5);
  EXPECT_GT(cmds.load(), 0);
  b.stop();
  talker.stop();
}

// A client flooding the real filter's reset service with 10 000 calls per second: the token bucket
// passes at most its rate on, the rest is dropped before any DDS work, and a 200 Hz DDS stream in the
// bridge's own process keeps its rate.
TEST_F(FoxgloveBridgeJs, ServiceCallFloodIsRateLimitedAndLeavesDdsRatesUnchanged) {
  const SecureFiles files;
  BridgeRun b(files.params("capabilities: [services]\nservice_whitelist: ['/bridge_test/filter/reset']\n"));
  RealFilter filter_stage(b, files.dir);
  core::Context talker("talker", "/bridge_test", b.peer_dds, ConfigNode());
  EstimateStream stream(talker, *b.ctx);
  const std::string req = hex_cdr(std_srvs::srv::dds_::Trigger_Request_());
  const std::string creds = authed(b.port, files);
  std::this_thread::sleep_for(500ms);  // matched
  const double before = stream.rate_over(2000ms);
  const auto t0 = std::chrono::steady_clock::now();
  std::future<nlohmann::json> flood = std::async(std::launch::async, [&] {
    return run_secure_client(creds + "callflood /bridge_test/filter/reset " + req + " 20000 10000");
  });
  std::this_thread::sleep_for(500ms);  // the flood is on
  const double during = stream.rate_over(1500ms);
  const auto j = flood.get();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stream.stop();
  // The filter counts its resets: the next one says how many of the flood reached it.
  const auto next = run_secure_client(creds + "call /bridge_test/filter/reset " + req);
  const std::string said = next["response"]["message"]["message"];
  const auto hash = said.find("requested reset #");
  ASSERT_NE(hash, std::string::npos) << next.dump();
  const int resets = std::stoi(said.substr(hash + 17)) - 1;
  std::cout << "estimate rate before " << before << " Hz, during the call flood " << during << " Hz; client sent "
            << j["sent"] << " calls in " << seconds << " s, " << j["responses"] << " answered, " << j["failures"]
            << " failed, the filter was reset " << resets << " times" << std::endl;
  EXPECT_GE(j["sent"].get<int>(), 15000) << j.dump();
  EXPECT_GT(before, 150.0);
  EXPECT_GT(during, 0.9 * before);
  // 50 Hz sustained + a burst of 20 over the flood and its 2 s tail.
  EXPECT_LE(resets, int(20 + 50 * seconds));
  EXPECT_GT(resets, 0);
  EXPECT_EQ(j["responses"].get<int>() + j["failures"].get<int>(), resets) << "every passed call is answered";
  b.stop();
  talker.stop();
  filter_stage.ctx.stop();
}

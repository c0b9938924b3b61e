// foxglove_bridge over real DDS, seen by a websocketpp client: a DDS reader exists only while a client
// subscribes, its QoS matches the writer (a latched prior reaches a late subscriber), and a topic whose
// writer goes away is unadvertised.
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <optional>

#include "bridge_test_env.hpp"
#include "flexstereo/core/messages.hpp"
#include "ws_test_client.hpp"

namespace flexstereo::bridge {
void register_bridge_components();
}

using namespace flexstereo;
using namespace std::chrono_literals;
using bridge::test::WsClient;
using nlohmann::json;

namespace {

/// Channel id of `topic` in the advertise messages received so far (0: not yet advertised).
uint32_t channel_id(WsClient& c, const std::string& topic, std::map<std::string, uint32_t>& known) {
  for (int i = 0; i < 50 && !known.count(topic); ++i)
    if (auto adv = c.next_op("advertise", 100ms))
      for (const auto& ch : (*adv)["channels"]) known[ch["topic"]] = ch["id"];
  return known.count(topic) ? known[topic] : 0;
}

}  // namespace

TEST(FoxgloveBridgeComponent, LazyReadersMatchingQosAndUnadvertise) {
  const int domain = flexstereo::test::test_domain(190, 40);
  const uint16_t port = bridge::test::free_port();
  auto bridge_dds = flexstereo::test::test_participant(domain, "bridge_test");
  auto talker_dds = flexstereo::test::test_participant(domain, "talker_test");
  bridge::register_bridge_components();
  core::Context bridge_ctx("foxglove_bridge", "/bridge_test", bridge_dds, bridge::test::bridge_params(port));
  auto bridge = core::ComponentRegistry::instance().create("foxglove_bridge", bridge_ctx);

  core::Context talker("talker", "/bridge_test", talker_dds, ConfigNode());
  auto est_pub = talker.create_publisher<msg::BaselineEstimate>("estimate", "state");
  auto prior_pub = talker.create_publisher<msg::BaselinePrior>("prior", "latched");
  msg::BaselinePrior prior;
  prior.parent_frame("i1");
  prior.child_frame("i2");
  prior.num_samples(1234);
  ASSERT_TRUE(prior_pub->publish(prior));  // once, before anyone reads it

  WsClient c(port);
  ASSERT_TRUE(c.wait_state(1));
  std::map<std::string, uint32_t> ids;
  const uint32_t est = channel_id(c, "/bridge_test/estimate", ids);
  const uint32_t pri = channel_id(c, "/bridge_test/prior", ids);
  ASSERT_NE(est, 0u);
  ASSERT_NE(pri, 0u);
  EXPECT_EQ(est_pub->matched(), 0u) << "no DDS reader while nobody subscribes";
  EXPECT_EQ(prior_pub->matched(), 0u);

  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", est}}, {{"id", 2}, {"channelId", pri}}}}});
  ASSERT_TRUE(est_pub->wait_for_matched(1, 5s));
  ASSERT_TRUE(prior_pub->wait_for_matched(1, 5s)) << "a transient-local writer needs a matching (latched) reader";
  // The prior was written before the reader existed: only transient-local durability delivers it.
  bool got_prior = false, got_est = false;
  for (int i = 0; i < 100 && !(got_prior && got_est); ++i) {
    msg::BaselineEstimate e;
    e.resets(i);
    est_pub->publish(e);
    while (auto f = c.next_binary(20ms)) {
      const uint32_t sub = bridge::test::frame_u32(*f, 1);
      got_est = got_est || sub == 1;
      if (sub == 2) {
        got_prior = true;
        msg::BaselinePrior decoded;
        flexstereo_msgs::msg::dds_::BaselinePrior_PubSubType ts;
        eprosima::fastrtps::rtps::SerializedPayload_t payload(uint32_t(f->size() - 13));
        std::memcpy(payload.data, f->data() + 13, f->size() - 13);
        payload.length = uint32_t(f->size() - 13);
        ASSERT_TRUE(ts.deserialize(&payload, &decoded));
        EXPECT_EQ(decoded, prior);
      }
    }
  }
  EXPECT_TRUE(got_est);
  EXPECT_TRUE(got_prior);

  c.send(json{{"op", "unsubscribe"}, {"subscriptionIds", {1}}});
  bool released = false;
  for (int i = 0; i < 100 && !released; ++i) {
    std::this_thread::sleep_for(20ms);
    released = est_pub->matched() == 0;
  }
  EXPECT_TRUE(released) << "the reader goes when the last client unsubscribes";

  est_pub.reset();
  std::optional<json> un;
  for (int i = 0; i < 50 && !un; ++i) un = c.next_op("unadvertise", 100ms);
  ASSERT_TRUE(un) << "a topic without writers is unadvertised";
  EXPECT_EQ((*un)["channelIds"], json::array({est}));
  bridge_ctx.stop();
}

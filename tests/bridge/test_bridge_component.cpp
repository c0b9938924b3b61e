// foxglove_bridge over real DDS, seen by a websocketpp client: a DDS reader exists only while a client
// subscribes, its QoS matches the writer (a latched prior reaches a late subscriber), and a topic whose
// writer goes away is unadvertised.
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <optional>

#include "bridge_services.hpp"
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

// A service is offered while one participant has both its request reader and its reply writer (in
// this process too: the bridge may share one with the stages); a client's endpoints, a lone request
// reader or a pair split over two participants are no server.
TEST(FoxgloveBridgeComponent, ServicesNeedARequestReaderAndAReplyWriterOfOneParticipant) {
  std::vector<core::EndpointInfo> eps;
  auto add = [&](uint8_t participant, bool writer, const std::string& dds_topic, const std::string& ros_type, bool local = false) {
    core::EndpointInfo e;
    e.guid.guidPrefix.value[0] = participant;
    e.guid.entityId.value[3] = uint8_t(eps.size());
    e.writer = writer;
    e.local = local;
    e.dds_topic = dds_topic;
    e.ros_topic = dds_topic.rfind("rt/", 0) == 0 ? dds_topic.substr(2) : "";
    e.ros_type = ros_type;
    eps.push_back(e);
  };
  const std::string trigger = "std_srvs/srv/Trigger";
  add(1, false, "rq/s/resetRequest", trigger + "_Request");  // a complete server
  add(1, true, "rr/s/resetReply", trigger + "_Response");
  add(2, false, "rq/s/get_parametersRequest", "rcl_interfaces/srv/GetParameters_Request", true);  // in this process
  add(2, true, "rr/s/get_parametersReply", "rcl_interfaces/srv/GetParameters_Response", true);
  add(3, true, "rq/s/resetRequest", trigger + "_Request");  // a client of /s/reset
  add(3, false, "rr/s/resetReply", trigger + "_Response");
  add(4, false, "rq/s/halfRequest", trigger + "_Request");  // no reply writer
  add(5, false, "rq/s/splitRequest", trigger + "_Request");  // reply writer on another participant
  add(6, true, "rr/s/splitReply", trigger + "_Response");
  add(1, true, "rt/s/estimate", "flexstereo_msgs/msg/BaselineEstimate");
  add(3, false, "rt/s/estimate", "flexstereo_msgs/msg/BaselineEstimate");
  const auto services = bridge::discover_services(eps);
  EXPECT_EQ(services, (std::map<std::string, std::string>{{"/s/get_parameters", "rcl_interfaces/srv/GetParameters"},
                                                          {"/s/reset", trigger}}));
  const auto g = bridge::connection_graph_of(eps, [](const core::EndpointInfo& e) {
    return e.guid.guidPrefix.value[0] == 1 ? std::string("filter") : std::string();
  });
  EXPECT_EQ(g.services.at("/s/reset"), std::set<std::string>{"filter"});
  EXPECT_EQ(g.services.size(), 2u);
  EXPECT_EQ(g.published.at("/s/estimate"), std::set<std::string>{"filter"});
  EXPECT_EQ(g.subscribed.at("/s/estimate").size(), 1u) << "unnamed: its GUID prefix";
}

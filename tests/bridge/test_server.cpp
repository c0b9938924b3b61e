// flexstereo_bridge over real sockets: the Foxglove protocol as a websocketpp client sees it, malformed
// requests answered with status messages, and a client that stops reading only loses its own frames.
#include <gtest/gtest.h>

#include <atomic>
#include <random>

#include "flexstereo/bridge/server.hpp"
#include "ws_test_client.hpp"

using namespace flexstereo::bridge;
using flexstereo::bridge::test::StalledClient;
using flexstereo::bridge::test::WsClient;
using nlohmann::json;

namespace {

ServerOptions local_options() {
  ServerOptions o;
  o.address = "127.0.0.1";
  o.port = 0;
  o.name = "bridge-test";
  return o;
}

ChannelInfo channel(const std::string& topic, bool latched = false) {
  ChannelInfo c;
  c.topic = topic;
  c.schema_name = "std_msgs/msg/Header";
  c.schema = "builtin_interfaces/Time stamp\nstring frame_id\n";
  c.latched = latched;
  return c;
}

template <class F>
bool eventually(F f) {
  for (int i = 0; i < 500; ++i) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::vector<uint8_t> bytes(std::size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = uint8_t(seed + i * 7);
  return v;
}

}  // namespace

TEST(BridgeServer, ServerInfoAdvertiseSubscribeFrameUnsubscribeUnadvertise) {
  std::atomic<int> demand_on{0}, demand_off{0};
  auto opt = local_options();
  opt.metadata["ROS_DISTRO"] = "jazzy";
  opt.on_demand = [&](uint32_t, bool has) { ++(has ? demand_on : demand_off); };
  Server server(opt);
  ASSERT_GT(server.port(), 0);
  const uint32_t a = server.add_channel(channel("/t/a"));

  WsClient c(server.port());
  ASSERT_TRUE(c.wait_state(1));
  EXPECT_EQ(c.subprotocol(), "foxglove.websocket.v1");
  const auto info = c.next_op("serverInfo");
  ASSERT_TRUE(info);
  EXPECT_EQ((*info)["name"], "bridge-test");
  EXPECT_TRUE((*info)["capabilities"].is_array());
  EXPECT_EQ((*info)["metadata"]["ROS_DISTRO"], "jazzy");
  EXPECT_TRUE((*info)["sessionId"].is_string());
  const auto adv = c.next_op("advertise");
  ASSERT_TRUE(adv);
  ASSERT_EQ((*adv)["channels"].size(), 1u);
  const auto& ch = (*adv)["channels"][0];
  EXPECT_EQ(ch["id"], a);
  EXPECT_EQ(ch["topic"], "/t/a");
  EXPECT_EQ(ch["encoding"], "cdr");
  EXPECT_EQ(ch["schemaName"], "std_msgs/msg/Header");
  EXPECT_EQ(ch["schemaEncoding"], "ros2msg");
  EXPECT_EQ(ch["schema"], channel("").schema);

  // A channel added later is advertised to connected clients.
  const uint32_t b = server.add_channel(channel("/t/b"));
  const auto adv_b = c.next_op("advertise");
  ASSERT_TRUE(adv_b);
  EXPECT_EQ((*adv_b)["channels"][0]["id"], b);

  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", a}}, {{"id", 8}, {"channelId", b}}}}});
  ASSERT_TRUE(eventually([&] { return server.subscribers(a) == 1 && server.subscribers(b) == 1; }));
  EXPECT_EQ(demand_on, 2);
  const auto payload = bytes(1000, 3);
  server.publish(a, 0x0102030405060708ull, payload.data(), payload.size());
  const auto f = c.next_binary();
  ASSERT_TRUE(f);
  ASSERT_EQ(f->size(), 13 + payload.size());
  EXPECT_EQ(uint8_t((*f)[0]), 0x01);
  EXPECT_EQ(test::frame_u32(*f, 1), 7u);
  EXPECT_EQ(test::frame_u64(*f, 5), 0x0102030405060708ull);
  EXPECT_EQ(std::vector<uint8_t>(f->begin() + 13, f->end()), payload);

  // After unsubscribe, nothing of `a` arrives: the next frame is `b`'s (frames keep their order).
  c.send(json{{"op", "unsubscribe"}, {"subscriptionIds", {7}}});
  ASSERT_TRUE(eventually([&] { return server.subscribers(a) == 0; }));
  EXPECT_EQ(demand_off, 1);
  server.publish(a, 1, payload.data(), 10);
  server.publish(b, 2, payload.data(), 20);
  const auto fb = c.next_binary();
  ASSERT_TRUE(fb);
  EXPECT_EQ(test::frame_u32(*fb, 1), 8u);
  EXPECT_EQ(fb->size(), 13u + 20);

  server.remove_channel(b);
  const auto un = c.next_op("unadvertise");
  ASSERT_TRUE(un);
  EXPECT_EQ((*un)["channelIds"], json::array({b}));
  EXPECT_EQ(server.subscribers(b), 0u);
  const auto stats = server.clients();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].sent, 2u);
  EXPECT_EQ(stats[0].dropped, 0u);
}

TEST(BridgeServer, MalformedRequestsGetErrorStatusAndTheConnectionSurvives) {
  Server server(local_options());
  const uint32_t a = server.add_channel(channel("/t/a"));
  WsClient c(server.port());
  ASSERT_TRUE(c.wait_state(1));
  ASSERT_TRUE(c.next_op("advertise"));
  const std::vector<std::string> bad = {
      "{not json",
      "[1,2,3]",
      R"({"op": 5})",
      R"({"op": "getParameters", "parameterNames": []})",
      R"({"op": "subscribe"})",
      R"({"op": "subscribe", "subscriptions": [{"id": -1, "channelId": 1}]})",
      R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 99}]})",
      R"({"op": "subscribe", "subscriptions": [{"id": 4294967296, "channelId": 1}]})",
      R"({"op": "unsubscribe", "subscriptionIds": "x"})",
  };
  for (const auto& text : bad) {
    SCOPED_TRACE(text);
    c.send(text);
    const auto s = c.next_op("status");
    ASSERT_TRUE(s);
    EXPECT_EQ((*s)["level"], 2);
    EXPECT_FALSE((*s)["message"].get<std::string>().empty());
  }
  c.send_binary(std::string("\x02\x00\x00\x00\x00", 5));  // client message data: no clientPublish here
  const auto s = c.next_op("status");
  ASSERT_TRUE(s);
  EXPECT_EQ((*s)["level"], 2);
  // Reusing a subscription id is refused; the first subscription still works.
  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", a}}}}});
  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", a}}}}});
  ASSERT_TRUE(c.next_op("status"));
  ASSERT_TRUE(eventually([&] { return server.subscribers(a) == 1; }));
  const uint8_t p[3] = {1, 2, 3};
  server.publish(a, 5, p, 3);
  ASSERT_TRUE(c.next_binary());

  // Random ASCII mutations of valid requests (fixed seed): whatever they parse to, the server answers or
  // ignores them and keeps serving this client.
  std::mt19937 rng(7);
  const std::string valid[] = {R"({"op":"subscribe","subscriptions":[{"id":55,"channelId":1}]})",
                               R"({"op":"unsubscribe","subscriptionIds":[55]})"};
  for (int i = 0; i < 300; ++i) {
    std::string m = valid[i % 2];
    for (int k = 0; k < 1 + i % 4; ++k) m[rng() % m.size()] = char(32 + rng() % 95);
    c.send(m);
  }
  server.publish(a, 6, p, 3);
  bool alive = false;
  for (int i = 0; i < 400 && !alive; ++i)
    if (auto f = c.next_binary(std::chrono::milliseconds(10))) alive = test::frame_u64(*f, 5) == 6;
  EXPECT_TRUE(alive) << "subscription 1 still delivers after the garbage";
  EXPECT_EQ(server.clients().size(), 1u);
}

TEST(BridgeServer, AcceptsBothSubprotocolsAndRejectsNone) {
  Server server(local_options());
  {
    WsClient sdk(server.port(), "foxglove.sdk.v1");
    ASSERT_TRUE(sdk.wait_state(1));
    EXPECT_EQ(sdk.subprotocol(), "foxglove.sdk.v1");
    EXPECT_TRUE(sdk.next_op("serverInfo"));
  }
  WsClient none(server.port(), "");
  EXPECT_TRUE(none.wait_state(2)) << "a client offering no Foxglove subprotocol must be refused";
}

TEST(BridgeServer, LatchedChannelReplaysTheLastMessageToNewSubscribers) {
  Server server(local_options());
  const uint32_t a = server.add_channel(channel("/t/prior", true));
  const auto payload = bytes(50, 9);
  server.publish(a, 42, payload.data(), payload.size());
  WsClient c(server.port());
  ASSERT_TRUE(c.wait_state(1));
  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 3}, {"channelId", a}}}}});
  const auto f = c.next_binary();
  ASSERT_TRUE(f);
  EXPECT_EQ(test::frame_u64(*f, 5), 42u);
  EXPECT_EQ(std::vector<uint8_t>(f->begin() + 13, f->end()), payload);
}

TEST(BridgeServer, RateLimitIsPerClientAndPerTopicPattern) {
  auto opt = local_options();
  opt.rate_limits = {{"/t/image.*", 5.0}};
  Server server(opt);
  const uint32_t img = server.add_channel(channel("/t/image_raw"));
  const uint32_t est = server.add_channel(channel("/t/estimate"));
  WsClient c(server.port());
  ASSERT_TRUE(c.wait_state(1));
  c.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", img}}, {{"id", 2}, {"channelId", est}}}}});
  ASSERT_TRUE(eventually([&] { return server.subscribers(img) == 1 && server.subscribers(est) == 1; }));
  const uint8_t p[4] = {};
  const int n = 50;
  for (int i = 0; i < n; ++i) {
    server.publish(img, i, p, 4);
    server.publish(est, i, p, 4);
  }
  const auto s = server.clients().at(0);
  EXPECT_GT(s.rate_limited, 0u);
  EXPECT_EQ(s.sent + s.rate_limited, uint64_t(2 * n));
  EXPECT_TRUE(eventually([&] { return c.binary_count() == s.sent; }));
  std::size_t est_frames = 0;
  while (auto f = c.next_binary(std::chrono::milliseconds(0))) est_frames += test::frame_u32(*f, 1) == 2;
  EXPECT_EQ(est_frames, std::size_t(n)) << "the unlimited topic keeps every message";
}


TEST(BridgeServer, StalledClientDoesNotBlockPublishAndLosesOnlyItsOwnLargeFrames) {
  auto opt = local_options();
  opt.send_budget_bytes = 1u << 20;
  opt.send_limit_bytes = 4u << 20;
  opt.large_frame_bytes = 64u << 10;
  Server server(opt);
  const uint32_t img = server.add_channel(channel("/t/image"));
  StalledClient stalled(server.port(), img);
  ASSERT_TRUE(stalled.ok());
  ASSERT_TRUE(eventually([&] { return server.subscribers(img) == 1; }));
  WsClient good(server.port());
  ASSERT_TRUE(good.wait_state(1));
  good.send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 9}, {"channelId", img}}}}});
  ASSERT_TRUE(eventually([&] { return server.subscribers(img) == 2; }));

  // 100 MB towards a client that reads nothing: publish must return every time (the test would hang
  // otherwise) and the stalled client's backlog stays bounded by dropping. The good client is paced (it
  // gets each frame before the next is published), so it stays under budget and must lose nothing.
  const auto payload = bytes(512u << 10, 1);
  const int n = 200;
  int received = 0;
  for (int i = 0; i < n; ++i) {
    server.publish(img, i, payload.data(), payload.size());
    const auto f = good.next_binary();
    ASSERT_TRUE(f) << "good client starved at frame " << i;
    ASSERT_EQ(f->size(), 13 + payload.size());
    EXPECT_EQ(test::frame_u64(*f, 5), uint64_t(i));
    ++received;
  }
  const auto stats = server.clients();
  ASSERT_EQ(stats.size(), 2u);
  const bool first_slow = stats[0].dropped >= stats[1].dropped;
  const ClientStats& slow = stats[first_slow ? 0 : 1];
  const ClientStats& fast = stats[first_slow ? 1 : 0];
  EXPECT_EQ(slow.sent + slow.dropped, uint64_t(n));
  EXPECT_GT(slow.dropped, uint64_t(n / 2)) << "only ~ (budget + socket buffers) / 512 KiB frames fit";
  EXPECT_EQ(fast.dropped, 0u);
  EXPECT_EQ(fast.sent, uint64_t(n));
  EXPECT_EQ(received, n);
  std::printf("stalled client: %llu sent, %llu dropped of %d x 512 KiB\n", (unsigned long long)slow.sent,
              (unsigned long long)slow.dropped, n);
}

// connectionGraph (read only, so open without TLS): the whole graph first, then only what changed.
TEST(BridgeServer, ConnectionGraphFirstWholeThenOnlyTheChanges) {
  auto opt = local_options();
  opt.connection_graph = true;
  Server server(opt);
  ConnectionGraph g;
  g.published["/a"] = {"sensors"};
  g.published["/b"] = {"estimation"};
  g.subscribed["/a"] = {"estimation", "depth"};
  g.services["/estimation/filter/reset"] = {"estimation"};
  server.set_connection_graph(g);
  WsClient c(server.port());
  const auto info = c.next_op("serverInfo");
  ASSERT_TRUE(info);
  EXPECT_EQ((*info)["capabilities"], json::array({"connectionGraph"}));
  c.send(json{{"op", "subscribeConnectionGraph"}});
  auto u = c.next_op("connectionGraphUpdate");
  ASSERT_TRUE(u);
  EXPECT_EQ((*u)["publishedTopics"].size(), 2u);
  EXPECT_EQ((*u)["subscribedTopics"][0]["subscriberIds"], json::array({"depth", "estimation"}));
  EXPECT_EQ((*u)["advertisedServices"][0]["name"], "/estimation/filter/reset");
  EXPECT_TRUE((*u)["removedTopics"].empty());
  // /b loses its publisher (gone from the graph), /a gains one, the service goes.
  g.published.erase("/b");
  g.published["/a"].insert("player");
  g.services.clear();
  server.set_connection_graph(g);
  u = c.next_op("connectionGraphUpdate");
  ASSERT_TRUE(u);
  ASSERT_EQ((*u)["publishedTopics"].size(), 1u) << u->dump();
  EXPECT_EQ((*u)["publishedTopics"][0]["publisherIds"], json::array({"player", "sensors"}));
  EXPECT_TRUE((*u)["subscribedTopics"].empty()) << "unchanged";
  EXPECT_EQ((*u)["removedTopics"], json::array({"/b"}));
  EXPECT_EQ((*u)["removedServices"], json::array({"/estimation/filter/reset"}));
}

// Without the services capability a service call frame is refused with a status; nothing is called.
TEST(BridgeServer, ServiceCallWithoutTheCapabilityIsRefused) {
  auto opt = local_options();
  std::atomic<int> calls{0};
  opt.on_service_call = [&](const ServiceCall&) { ++calls; };
  Server server(opt);
  WsClient c(server.port());
  ASSERT_TRUE(c.next_op("serverInfo"));
  std::string frame("\x02", 1);
  frame += std::string(12, '\0');  // service 0, call 0, no encoding, no payload
  c.send_binary(frame);
  const auto s = c.next_op("status");
  ASSERT_TRUE(s);
  EXPECT_NE((*s)["message"].get<std::string>().find("services"), std::string::npos);
  EXPECT_EQ(calls.load(), 0);
  ServerOptions open = local_options();
  open.services = {".*"};
  EXPECT_THROW(Server{open}, std::invalid_argument) << "services need TLS and authentication";
}

// Replies and status frames obey the send limit like data does: a client that sends requests and reads
// nothing cannot make the server queue without bound.
TEST(BridgeServer, RepliesToAClientThatReadsNothingStayWithinTheSendLimit) {
  auto opt = local_options();
  opt.send_limit_bytes = 1u << 20;
  Server server(opt);
  const uint32_t ch = server.add_channel(channel("/t/a"));
  StalledClient stalled(server.port(), ch);
  ASSERT_TRUE(stalled.ok());
  ASSERT_TRUE(eventually([&] { return server.subscribers(ch) == 1; }));
  const uint64_t id = server.clients().at(0).id;
  const std::string big_status(16u << 10, 'x');
  for (int i = 0; i < 200; ++i) server.broadcast_status(0, big_status);  // 3.2 MB: past the limit
  for (int i = 0; i < 40000; ++i) {  // ~2 MB more of parameter answers, each small
    ParameterRequest r;
    r.client = id;
    r.id = "get-" + std::to_string(i);
    server.parameter_values(r, "[]");
  }
  const std::size_t backlog = server.clients().at(0).backlog_bytes;
  EXPECT_LE(backlog, opt.send_limit_bytes + big_status.size() + 1024) << "backlog " << backlog << " bytes";
}

// A client that never answers the close handshake: the server still shuts down within its grace, and
// the connection goes before the io service it belongs to (a sanitized build sees any use after free).
TEST(BridgeServer, ShutsDownWithAClientThatNeverAnswersTheClose) {
  auto server = std::make_unique<Server>(local_options());
  const uint32_t ch = server->add_channel(channel("/t/a"));
  StalledClient stalled(server->port(), ch);
  ASSERT_TRUE(stalled.ok());
  ASSERT_TRUE(eventually([&] { return server->subscribers(ch) == 1; }));
  const auto big = bytes(256u << 10, 1);
  for (int i = 0; i < 20; ++i) server->publish(ch, uint64_t(i), big.data(), big.size());  // its socket is full
  const auto t0 = std::chrono::steady_clock::now();
  server.reset();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
}

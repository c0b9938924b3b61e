// What Server::publish costs the DDS callback that calls it, for a 692 KB stereo-pair-sized payload and
// a 2 KB estimate-sized one: to a client that keeps up (frame built + posted), to a stalled client
// (over budget: counted drop), and the loopback latency until a websocketpp client has the frame.
//   build/tests/bridge/bench_bridge
#include <benchmark/benchmark.h>

#include <chrono>

#include "flexstereo/bridge/server.hpp"
#include "ws_test_client.hpp"

using namespace flexstereo::bridge;
using nlohmann::json;

namespace {

struct Setup {
  Server server;
  uint32_t channel;
  explicit Setup(ServerOptions o) : server(std::move(o)) {
    ChannelInfo c;
    c.topic = "/bench/image";
    c.schema_name = "sensor_msgs/msg/Image";
    channel = server.add_channel(c);
  }
  static ServerOptions options() {
    ServerOptions o;
    o.address = "127.0.0.1";
    o.port = 0;
    return o;
  }
  void wait_subscribers(std::size_t n) {
    while (server.subscribers(channel) < n) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  /// A websocketpp client subscribed to the channel.
  std::unique_ptr<test::WsClient> reading_client() {
    auto c = std::make_unique<test::WsClient>(server.port());
    c->wait_state(1);
    c->send(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 1}, {"channelId", channel}}}}});
    wait_subscribers(1);
    return c;
  }
};

// Time of publish() alone, paced so the reading client is always under budget (nothing dropped).
void BM_PublishToReadingClient(benchmark::State& state) {
  Setup s(Setup::options());
  auto c = s.reading_client();
  const std::vector<uint8_t> payload(std::size_t(state.range(0)), 7);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    s.server.publish(s.channel, 1, payload.data(), payload.size());
    const auto t1 = std::chrono::steady_clock::now();
    if (!c->next_binary()) state.SkipWithError("frame lost");
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
  }
  state.counters["dropped"] = double(s.server.clients().at(0).dropped);
}

// publish() to a client that never reads: after the budget fills, every call is a counted drop.
void BM_PublishToStalledClient(benchmark::State& state) {
  Setup s(Setup::options());
  test::StalledClient stalled(s.server.port(), s.channel);
  s.wait_subscribers(1);
  const std::vector<uint8_t> payload(std::size_t(state.range(0)), 7);
  for (int i = 0; i < 100; ++i) s.server.publish(s.channel, 1, payload.data(), payload.size());  // fill it
  for (auto _ : state) s.server.publish(s.channel, 1, payload.data(), payload.size());
  const auto st = s.server.clients().at(0);
  state.counters["sent"] = double(st.sent);
  state.counters["dropped"] = double(st.dropped);
}

// publish() until the client's message handler has the whole frame (loopback, one io thread each).
void BM_LatencyToClient(benchmark::State& state) {
  Setup s(Setup::options());
  auto c = s.reading_client();
  const std::vector<uint8_t> payload(std::size_t(state.range(0)), 7);
  for (auto _ : state) {
    s.server.publish(s.channel, 1, payload.data(), payload.size());
    if (!c->next_binary()) state.SkipWithError("frame lost");
  }
}

}  // namespace

BENCHMARK(BM_PublishToReadingClient)->Arg(2048)->Arg(692 * 1024)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PublishToStalledClient)->Arg(2048)->Arg(692 * 1024)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LatencyToClient)->Arg(2048)->Arg(692 * 1024)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();

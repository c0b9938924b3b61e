// The bridge's protocol state without sockets (components/bridge/src/sessions.hpp): a fake link records
// what each client would be sent. Acting capabilities stay locked, only allowlisted services and
// parameters are reachable, parameter requests and subscriptions parse and filter as the spec says.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "auth.hpp"
#include "protocol.hpp"
#include "sessions.hpp"

using namespace flexstereo::bridge;
using nlohmann::json;

namespace {

class FakeLink : public Link {
 public:
  void post(std::string frame, bool binary) override { (binary ? binary_ : text_).push_back(std::move(frame)); }
  void refresh() override {}
  std::size_t backlog() const override { return 0; }
  void close(const std::string&) override {}
  /// The JSON frames with this op, in order.
  std::vector<json> ops(const std::string& op) const {
    std::vector<json> out;
    for (const auto& t : text_) {
      const json j = json::parse(t);
      if (j.value("op", "") == op) out.push_back(j);
    }
    return out;
  }
  std::vector<std::string> text_, binary_;
};

/// Acting capabilities as the server runs them once the locks passed (the transport enforces TLS).
ServerOptions acting() {
  ServerOptions o;
  o.tls.cert_file = "cert.pem";
  o.auth_token = "0123456789abcdef0123";
  o.services = {"/flexstereo/filter/reset"};
  o.parameters = {"/flexstereo/depth\\.matcher\\..*"};
  o.parameters_subscribe = true;
  return o;
}

std::string service_call_frame(uint32_t service, uint32_t call, const std::string& encoding, const std::string& payload) {
  std::string f(1, char(protocol::kOpServiceCallRequest));
  for (uint32_t v : {service, call, uint32_t(encoding.size())})
    for (int i = 0; i < 4; ++i) f += char((v >> (8 * i)) & 0xff);
  return f + encoding + payload;
}

}  // namespace

TEST(BridgeLocks, ActingCapabilitiesNeedTlsAndClientAuthentication) {
  ServerOptions o;
  EXPECT_NO_THROW(check_locks(o)) << "read only: no lock needed";
  o.connection_graph = true;
  EXPECT_NO_THROW(check_locks(o)) << "connectionGraph is read only";
  for (int which = 0; which < 3; ++which) {
    ServerOptions a;
    if (which == 0) a.client_publish.topics = {"/x"};
    if (which == 1) a.services = {"/x"};
    if (which == 2) a.parameters = {"/x"};
    EXPECT_THROW(check_locks(a), std::invalid_argument) << which << ": no TLS";
    a.tls.cert_file = "cert.pem";
    EXPECT_THROW(check_locks(a), std::invalid_argument) << which << ": TLS but nobody authenticated";
    a.tls.client_ca_file = "ca.pem";
    EXPECT_NO_THROW(check_locks(a)) << which << ": client certificates";
    a.tls.client_ca_file.clear();
    a.auth_token = "0123456789abcdef0123";
    EXPECT_NO_THROW(check_locks(a)) << which << ": a token";
  }
}

TEST(BridgeLocks, TokenFromQueryOrBearerHeaderComparedWhole) {
  EXPECT_EQ(presented_token("/?x=1&token=abc&y=2", ""), "abc");
  EXPECT_EQ(presented_token("/", "Bearer xyz"), "xyz");
  EXPECT_EQ(presented_token("/", "Basic xyz"), "");
  EXPECT_TRUE(same_secret("abc", "abc"));
  EXPECT_FALSE(same_secret("abc", "abcd"));
  EXPECT_FALSE(same_secret("", "abc"));
  EXPECT_FALSE(same_secret("abd", "abc"));
}

TEST(BridgeProtocol, ParameterRequestsParse) {
  auto r = protocol::parse_request(
      R"({"op":"setParameters","id":"s1","parameters":[{"name":"/n.a","value":3,"type":"float64"},{"name":"/n.b","value":true}]})");
  EXPECT_TRUE(r.errors.empty());
  EXPECT_EQ(r.op, protocol::Request::kSetParameters);
  EXPECT_EQ(r.request_id, "s1");
  ASSERT_EQ(r.parameters.size(), 2u);
  EXPECT_EQ(r.parameters[0]["type"], "float64") << "the float64 hint survives: 3 is a double here";
  EXPECT_FALSE(r.parameters[1].contains("type"));

  r = protocol::parse_request(R"({"op":"subscribeParameterUpdates","parameterNames":["/n.a","/n.b"]})");
  EXPECT_TRUE(r.errors.empty());
  EXPECT_EQ(r.op, protocol::Request::kSubscribeParameters);
  EXPECT_EQ(r.parameter_names, (std::vector<std::string>{"/n.a", "/n.b"}));
  r = protocol::parse_request(R"({"op":"unsubscribeParameterUpdates","parameterNames":[]})");
  EXPECT_EQ(r.op, protocol::Request::kUnsubscribeParameters);

  for (const char* bad : {R"({"op":"subscribeParameterUpdates"})", R"({"op":"getParameters","parameterNames":"x"})",
                          R"({"op":"setParameters","parameters":[{"name":"/n.a"}]})",
                          R"({"op":"setParameters","parameters":[{"name":"/n.a","value":1,"type":7}]})",
                          R"({"op":"subscribeParameterUpdates","parameterNames":[3]})"}) {
    SCOPED_TRACE(bad);
    r = protocol::parse_request(bad);
    EXPECT_FALSE(r.errors.empty());
    EXPECT_TRUE(r.parameters.empty());
    if (r.op == protocol::Request::kGetParameters) FAIL() << "a malformed get must not become a get of everything";
  }
}

TEST(BridgeSessions, ParametersSubscribeIsAdvertisedOnlyWithParameters) {
  ServerOptions plain;
  Sessions s(plain);
  auto link = std::make_shared<FakeLink>();
  const uint64_t id = s.open(link, "1.2.3.4:5", protocol::kSubprotocolV1);
  EXPECT_EQ(link->ops("serverInfo").at(0)["capabilities"], json::array());
  s.on_text(id, R"({"op":"subscribeParameterUpdates","parameterNames":["/n.a"]})");
  ASSERT_EQ(link->ops("status").size(), 1u);
  EXPECT_NE(link->ops("status")[0]["message"].get<std::string>().find("parametersSubscribe"), std::string::npos);
  EXPECT_TRUE(s.parameter_subscriptions().empty());

  Sessions a(acting());
  auto l2 = std::make_shared<FakeLink>();
  a.open(l2, "1.2.3.4:6", protocol::kSubprotocolV1);
  EXPECT_EQ(l2->ops("serverInfo").at(0)["capabilities"], json::array({"services", "parameters", "parametersSubscribe"}));
  EXPECT_EQ(l2->ops("serverInfo").at(0)["supportedEncodings"], json::array({"cdr"}));

  ServerOptions no_updates = acting();  // parameters without parametersSubscribe
  no_updates.parameters_subscribe = false;
  Sessions n(no_updates);
  auto l3 = std::make_shared<FakeLink>();
  const uint64_t id3 = n.open(l3, "1.2.3.4:7", protocol::kSubprotocolV1);
  EXPECT_EQ(l3->ops("serverInfo").at(0)["capabilities"], json::array({"services", "parameters"}));
  n.on_text(id3, R"({"op":"subscribeParameterUpdates","parameterNames":[]})");
  EXPECT_EQ(l3->ops("status").size(), 1u);
  EXPECT_TRUE(n.parameter_subscriptions().empty());
}

TEST(BridgeSessions, OnlyAllowlistedServicesAreAdvertisedAndCallable) {
  ServerOptions o = acting();
  std::vector<ServiceCall> calls;
  o.on_service_call = [&](const ServiceCall& c) { calls.push_back(c); };
  Sessions s(o);
  EXPECT_EQ(s.add_service({"/flexstereo/shutdown", "std_srvs/srv/Trigger", "", "bool success\nstring message\n"}), 0u);
  const uint32_t reset = s.add_service({"/flexstereo/filter/reset", "std_srvs/srv/Trigger", "", "bool success\nstring message\n"});
  ASSERT_GT(reset, 0u);
  auto link = std::make_shared<FakeLink>();
  const uint64_t id = s.open(link, "1.2.3.4:5", protocol::kSubprotocolV1);
  const auto adv = link->ops("advertiseServices");
  ASSERT_EQ(adv.size(), 1u);
  ASSERT_EQ(adv[0]["services"].size(), 1u);
  EXPECT_EQ(adv[0]["services"][0]["name"], "/flexstereo/filter/reset");
  EXPECT_EQ(adv[0]["services"][0]["response"]["schemaName"], "std_srvs/srv/Trigger_Response");

  s.on_binary(id, service_call_frame(reset + 1, 1, "cdr", std::string("\0\1\0\0", 4)));  // not advertised
  s.on_binary(id, service_call_frame(reset, 2, "json", "{}"));
  s.on_binary(id, service_call_frame(reset, 3, "cdr", "").substr(0, 8));  // cut short
  EXPECT_TRUE(calls.empty()) << "nothing off the allowlist, in another encoding or malformed is called";
  const auto failures = link->ops("serviceCallFailure");
  ASSERT_EQ(failures.size(), 2u);
  EXPECT_NE(failures[0]["message"].get<std::string>().find("unknown service id"), std::string::npos);
  EXPECT_NE(failures[1]["message"].get<std::string>().find("only cdr"), std::string::npos);
  EXPECT_EQ(link->ops("status").size(), 1u) << "the malformed frame";

  s.on_binary(id, service_call_frame(reset, 4, "cdr", std::string("\0\1\0\0\0", 5)));
  ASSERT_EQ(calls.size(), 1u);
  EXPECT_EQ(calls[0].service, "/flexstereo/filter/reset");
  EXPECT_EQ(calls[0].call_id, 4u);
  EXPECT_EQ(calls[0].remote, "1.2.3.4:5");
  EXPECT_EQ(calls[0].payload.size(), 5u);
  const uint8_t reply[] = {0, 1, 0, 0, 1};
  s.answer(calls[0], protocol::service_call_response(calls[0], reply, sizeof reply), true);
  ASSERT_EQ(link->binary_.size(), 1u);
  EXPECT_EQ(uint8_t(link->binary_[0][0]), protocol::kOpServiceCallResponse);
  EXPECT_EQ(s.clients().at(0).service_calls, 1u);
}

TEST(BridgeSessions, ServiceCallsShareTheClientsTokenBucket) {
  ServerOptions o = acting();
  o.client_publish.burst = 3;
  o.client_publish.max_rate_hz = 0.1;
  int calls = 0;
  o.on_service_call = [&](const ServiceCall&) { ++calls; };
  Sessions s(o);
  const uint32_t reset = s.add_service({"/flexstereo/filter/reset", "std_srvs/srv/Trigger", "", ""});
  auto link = std::make_shared<FakeLink>();
  const uint64_t id = s.open(link, "1.2.3.4:5", protocol::kSubprotocolV1);
  for (int i = 0; i < 50; ++i) s.on_binary(id, service_call_frame(reset, uint32_t(i), "cdr", std::string("\0\1\0\0", 4)));
  EXPECT_EQ(calls, 3) << "the burst, then nothing (no reply either: a reply per dropped call would feed a flood)";
  EXPECT_EQ(s.clients().at(0).client_messages_refused, 47u);
}

TEST(BridgeSessions, ParameterRequestsAndUpdatesStayWithinTheAllowlist) {
  ServerOptions o = acting();
  std::vector<ParameterRequest> requests;
  o.on_parameter_request = [&](const ParameterRequest& r) { requests.push_back(r); };
  Sessions s(o);
  auto a = std::make_shared<FakeLink>(), b = std::make_shared<FakeLink>();
  const uint64_t ida = s.open(a, "1.2.3.4:5", protocol::kSubprotocolV1);
  const uint64_t idb = s.open(b, "1.2.3.4:6", protocol::kSubprotocolV1);
  const std::string ok = "/flexstereo/depth.matcher.uniqueness_ratio", off = "/flexstereo/depth.preview_rate_hz";

  s.on_text(ida, R"({"op":"setParameters","id":"s1","parameters":[{"name":")" + off + R"(","value":1.0},{"name":")" + ok +
                     R"(","value":20}]})");
  ASSERT_EQ(requests.size(), 1u);
  EXPECT_TRUE(requests[0].set);
  EXPECT_EQ(requests[0].names, std::vector<std::string>{ok}) << "only the allowlisted name is passed on";
  ASSERT_EQ(a->ops("status").size(), 1u);
  EXPECT_NE(a->ops("status")[0]["message"].get<std::string>().find("param_whitelist"), std::string::npos);
  // The answer drops anything off the allowlist the node might have sent.
  s.parameter_values(requests[0], json::array({{{"name", ok}, {"value", 20}}, {{"name", off}, {"value", 1.0}}}).dump());
  const auto values = a->ops("parameterValues");
  ASSERT_EQ(values.size(), 1u);
  EXPECT_EQ(values[0]["id"], "s1");
  EXPECT_EQ(values[0]["parameters"], json::array({{{"name", ok}, {"value", 20}}}));

  // Updates: a subscribed to ok (off silently ignored), b to everything; then a unsubscribes all.
  s.on_text(ida, R"({"op":"subscribeParameterUpdates","parameterNames":[")" + ok + R"(",")" + off + R"("]})");
  s.on_text(idb, R"({"op":"subscribeParameterUpdates","parameterNames":[]})");
  const auto subs = s.parameter_subscriptions();
  EXPECT_TRUE(subs.all);
  EXPECT_EQ(subs.names, std::set<std::string>{ok});
  const std::string other_ok = "/flexstereo/depth.matcher.block_size";
  s.parameter_updates(json::array({{{"name", ok}, {"value", 21}}, {{"name", other_ok}, {"value", 9}}, {{"name", off}, {"value", 3.0}}}).dump());
  auto ua = a->ops("parameterValues"), ub = b->ops("parameterValues");
  ASSERT_EQ(ua.size(), 2u);
  EXPECT_EQ(ua[1]["parameters"], json::array({{{"name", ok}, {"value", 21}}}));
  EXPECT_FALSE(ua[1].contains("id")) << "an update answers no request";
  ASSERT_EQ(ub.size(), 1u);
  EXPECT_EQ(ub[0]["parameters"].size(), 2u) << "every allowlisted one, never " << off;
  s.on_text(ida, R"({"op":"unsubscribeParameterUpdates","parameterNames":[]})");
  s.parameter_updates(json::array({{{"name", ok}, {"value", 22}}}).dump());
  EXPECT_EQ(a->ops("parameterValues").size(), 2u);
  EXPECT_EQ(b->ops("parameterValues").size(), 2u);
  s.close(idb);
  EXPECT_TRUE(s.parameter_subscriptions().empty());
}

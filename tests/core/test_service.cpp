// ROS 2 services (core/service.hpp) and live parameters (core/parameters.hpp) over a real DDS
// participant: an in-process Fast DDS client with rmw_fastrtps's sample-identity convention. The
// rmw_cyclonedds header convention against a real Cyclone client is tests/interop (interop_services).
#include <gtest/gtest.h>

#include <fastdds/dds/publisher/DataWriter.hpp>

#include <atomic>
#include <thread>

#include "dds_participant.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/services.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;
namespace pt = msg::ParameterType;

namespace {


std_srvs::srv::dds_::Trigger_Request_ trigger() { return {}; }

msg::ParameterValue double_value(double d) {
  msg::ParameterValue v;
  v.type(pt::PARAMETER_DOUBLE);
  v.double_value(d);
  return v;
}
msg::ParameterValue int_value(int64_t i) {
  msg::ParameterValue v;
  v.type(pt::PARAMETER_INTEGER);
  v.integer_value(i);
  return v;
}
msg::Parameter parameter(const std::string& name, const msg::ParameterValue& v) {
  msg::Parameter p;
  p.name(name);
  p.value(v);
  return p;
}

}  // namespace

TEST(ServiceNames, RosConventionOnTheWire) {
  EXPECT_EQ(core::service_request_topic("/flexstereo/filter/reset"), "rq/flexstereo/filter/resetRequest");
  EXPECT_EQ(core::service_reply_topic("/flexstereo/filter/reset"), "rr/flexstereo/filter/resetReply");
  EXPECT_THROW(core::service_request_topic("relative"), std::invalid_argument);
  EXPECT_EQ(core::service_of_request_topic("rq/flexstereo/filter/resetRequest"), "/flexstereo/filter/reset");
  EXPECT_EQ(core::service_of_request_topic("rr/flexstereo/filter/resetReply"), "");
  EXPECT_EQ(core::service_of_request_topic("rt/flexstereo/estimate"), "");
  auto participant = test::test_participant(test::test_domain(100, 100), "names_test");
  core::Context ctx("filter", "/flexstereo_test", participant, ConfigNode());
  EXPECT_EQ(ctx.topic("~/reset"), "/flexstereo_test/filter/reset");
  EXPECT_EQ(ctx.topic("reset"), "/flexstereo_test/reset");
  EXPECT_EQ(ctx.topic("/abs/reset"), "/abs/reset");
}

TEST(ServiceConvention, ByVendor) {
  eprosima::fastrtps::rtps::GUID_t g;
  g.guidPrefix.value[0] = 0x01;
  g.guidPrefix.value[1] = 0x0f;
  EXPECT_EQ(core::convention_for(g, std::nullopt), core::ServiceConvention::kSampleIdentity);
  g.guidPrefix.value[1] = 0x10;
  EXPECT_EQ(core::convention_for(g, std::nullopt), core::ServiceConvention::kRequestHeader);
  // Discovery's vendor id wins over what the prefix looks like.
  EXPECT_EQ(core::convention_for(g, std::array<uint8_t, 2>{0x01, 0x0f}), core::ServiceConvention::kSampleIdentity);
  g.guidPrefix.value[1] = 0x0f;
  EXPECT_EQ(core::convention_for(g, std::array<uint8_t, 2>{0x01, 0x10}), core::ServiceConvention::kRequestHeader);
}

TEST(ServiceConvention, RequestHeaderSplitsAndJoinsInEitherByteOrder) {
  for (const uint8_t order : {0x00, 0x01}) {
    const core::RequestHeader h{0x0102030405060708ull, 42};
    std::vector<uint8_t> body = {0x00, order, 0x00, 0x00, 1, 0, 0, 0, 'x', 0};  // encapsulation + a body
    const std::vector<uint8_t> wire = core::join_request_header(h, body);
    ASSERT_EQ(wire.size(), body.size() + core::kRequestHeaderSize);
    EXPECT_EQ(wire[4], order ? 0x08 : 0x01) << "first byte of the client id in the payload's byte order";
    core::RequestHeader back;
    std::vector<uint8_t> body_back;
    ASSERT_TRUE(core::split_request_header(wire, back, body_back));
    EXPECT_EQ(back.client_id, h.client_id);
    EXPECT_EQ(back.sequence_number, h.sequence_number);
    EXPECT_EQ(body_back, body);
  }
  core::RequestHeader h;
  std::vector<uint8_t> out;
  EXPECT_FALSE(core::split_request_header({0x00, 0x01, 0, 0, 1, 2}, h, out)) << "too short";
  EXPECT_FALSE(core::split_request_header(std::vector<uint8_t>(40, 0x07), h, out)) << "not classic CDR";
}

TEST(Service, TriggerRoundTripInProcess) {
  auto participant = test::test_participant(test::test_domain(100, 100), "service_test");
  core::Context server_ctx("filter", "/flexstereo_test", participant, ConfigNode());
  core::Context client_ctx("caller", "/flexstereo_test", participant, ConfigNode());
  std::atomic<int> calls{0};
  auto server = server_ctx.create_service<srv::Trigger>(
      "~/reset", [&](const std_srvs::srv::dds_::Trigger_Request_&, std_srvs::srv::dds_::Trigger_Response_& res) {
        res.success(true);
        res.message("reset #" + std::to_string(++calls));
      });
  EXPECT_EQ(server->service_name(), "/flexstereo_test/filter/reset");
  auto client = client_ctx.create_client<srv::Trigger>("/flexstereo_test/filter/reset");
  ASSERT_TRUE(client->wait_for_service(5s));
  for (int i = 1; i <= 3; ++i) {
    const auto res = client->call(trigger(), 5s);
    ASSERT_TRUE(res.has_value()) << "call " << i;
    EXPECT_TRUE(res->success());
    EXPECT_EQ(res->message(), "reset #" + std::to_string(i));
  }
  EXPECT_EQ(server->stats().requests, 3u);
  EXPECT_EQ(server->stats().replies, 3u);
  // The wire names and types ROS 2 tools look for.
  bool request_seen = false, reply_seen = false;
  for (const auto& e : participant->topic_graph().endpoints()) {
    if (e.dds_topic == "rq/flexstereo_test/filter/resetRequest" && !e.writer)
      request_seen = e.dds_type == "std_srvs::srv::dds_::Trigger_Request_" && e.reliable && !e.transient_local;
    if (e.dds_topic == "rr/flexstereo_test/filter/resetReply" && e.writer)
      reply_seen = e.dds_type == "std_srvs::srv::dds_::Trigger_Response_";
  }
  EXPECT_TRUE(request_seen);
  EXPECT_TRUE(reply_seen);
}

TEST(Service, EachClientGetsOnlyItsOwnReplies) {
  auto participant = test::test_participant(test::test_domain(100, 100), "service_test2");
  core::Context server_ctx("node", "/flexstereo_test", participant, ConfigNode());
  core::Context a_ctx("a", "/flexstereo_test", participant, ConfigNode());
  core::Context b_ctx("b", "/flexstereo_test", participant, ConfigNode());
  auto server = server_ctx.create_service<srv::GetParameterTypes>(
      "~/echo", [](const rcl_interfaces::srv::dds_::GetParameterTypes_Request_& req,
                   rcl_interfaces::srv::dds_::GetParameterTypes_Response_& res) {
        for (const auto& n : req.names()) res.types().push_back(static_cast<uint8_t>(n.size()));
      });
  auto a = a_ctx.create_client<srv::GetParameterTypes>("/flexstereo_test/node/echo");
  auto b = b_ctx.create_client<srv::GetParameterTypes>("/flexstereo_test/node/echo");
  ASSERT_TRUE(a->wait_for_service(5s));
  ASSERT_TRUE(b->wait_for_service(5s));
  std::atomic<int> a_done{0}, b_done{0}, wrong{0};
  for (int i = 0; i < 10; ++i) {
    rcl_interfaces::srv::dds_::GetParameterTypes_Request_ ra, rb;
    ra.names({std::string(1 + i, 'a')});
    rb.names({std::string(20 + i, 'b'), "x"});
    ASSERT_TRUE(a->async_call(ra, 5s, [&, i](auto r) {
      if (!r || r->types() != std::vector<uint8_t>{static_cast<uint8_t>(1 + i)}) ++wrong;
      ++a_done;
    }));
    ASSERT_TRUE(b->async_call(rb, 5s, [&, i](auto r) {
      if (!r || r->types() != std::vector<uint8_t>{static_cast<uint8_t>(20 + i), 1}) ++wrong;
      ++b_done;
    }));
  }
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while ((a_done < 10 || b_done < 10) && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  EXPECT_EQ(a_done, 10);
  EXPECT_EQ(b_done, 10);
  EXPECT_EQ(wrong, 0);
}

TEST(Service, BadRequestsAreDroppedAndThrowingCallbacksAnswered) {
  auto participant = test::test_participant(test::test_domain(100, 100), "service_test3");
  core::Context server_ctx("node", "/flexstereo_test", participant, ConfigNode());
  core::Context client_ctx("caller", "/flexstereo_test", participant, ConfigNode());
  std::atomic<bool> fail{true};  // read on the server's executor
  auto server = server_ctx.create_service<srv::Trigger>(
      "~/flaky", [&](const std_srvs::srv::dds_::Trigger_Request_&, std_srvs::srv::dds_::Trigger_Response_& res) {
        if (fail) throw std::runtime_error("boom");
        res.success(true);
      });
  // Garbage on the request topic: not a Trigger request (too short for its one octet).
  auto* topic = participant->serialized_topic("rq/flexstereo_test/node/flakyRequest", "std_srvs::srv::dds_::Trigger_Request_");
  auto* raw = participant->dds_publisher()->create_datawriter(topic, participant->writer_qos("service"));
  ASSERT_NE(raw, nullptr);
  auto client = client_ctx.create_client<srv::Trigger>("/flexstereo_test/node/flaky");
  ASSERT_TRUE(client->wait_for_service(5s));
  // Volatile and reliable: a sample written before the raw writer matched the server's reader is lost.
  for (int k = 0; k < 500; ++k) {
    eprosima::fastdds::dds::PublicationMatchedStatus st;
    raw->get_publication_matched_status(st);
    if (st.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  core::SerializedSample junk{{0x00, 0x01, 0x00, 0x00}};
  ASSERT_TRUE(raw->write(&junk));
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (server->stats().malformed == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(server->stats().malformed, 1u);
  auto res = client->call(trigger(), 5s);
  ASSERT_TRUE(res.has_value()) << "a throwing callback still answers";
  EXPECT_FALSE(res->success());
  EXPECT_EQ(server->stats().callback_errors, 1u);
  fail = false;
  res = client->call(trigger(), 5s);
  ASSERT_TRUE(res.has_value());
  EXPECT_TRUE(res->success());
  participant->dds_publisher()->delete_datawriter(raw);
}

TEST(Service, TypeNameTakenByTheGeneratedTypeIsRefused) {
  auto participant = test::test_participant(test::test_domain(100, 100), "service_test4");
  participant->topic<msg::Imu>("rt/x");
  EXPECT_THROW(participant->serialized_topic("rq/xRequest", "sensor_msgs::msg::dds_::Imu_"), std::invalid_argument);
}

class ParametersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    participant_ = test::test_participant(test::test_domain(100, 100), "param_test");
    node_ = std::make_unique<core::Context>("depth", "/flexstereo_test", participant_, ConfigNode());
    caller_ = std::make_unique<core::Context>("caller", "/flexstereo_test", participant_, ConfigNode());
    params_ = std::make_unique<core::ParameterServer>(*node_);
    params_->declare_double("preview_rate_hz", 0.0, "preview rate", {0.0, 30.0, 0.0}, [this](double v) {
      rate_ = v;
      return std::string();
    });
    params_->declare_int("matcher.uniqueness_ratio", 50, "percent", {0, 100, 5}, [this](int64_t v) {
      ratio_ = v;
      return v == 95 ? std::string("the matcher refuses 95") : std::string();
    });
    params_->declare_bool("fallback_to_prior", false, "use the prior", [](bool) { return std::string(); });
  }
  template <class Srv>
  auto client(const std::string& name) {
    auto c = caller_->create_client<Srv>("/flexstereo_test/depth/" + name);
    EXPECT_TRUE(c->wait_for_service(5s));
    return c;
  }
  std::shared_ptr<core::Participant> participant_;
  std::unique_ptr<core::Context> node_, caller_;
  std::unique_ptr<core::ParameterServer> params_;
  double rate_ = -1.0;
  int64_t ratio_ = -1;
};

TEST_F(ParametersTest, SetChecksTypeRangeStepAndName) {
  auto set = client<srv::SetParameters>("set_parameters");
  rcl_interfaces::srv::dds_::SetParameters_Request_ req;
  req.parameters({parameter("preview_rate_hz", double_value(2.0)),    // ok
                  parameter("preview_rate_hz", double_value(31.0)),   // out of range
                  parameter("preview_rate_hz", int_value(2)),         // `ros2 param set x 2`: an integer
                  parameter("matcher.uniqueness_ratio", int_value(52)),  // off its step
                  parameter("matcher.uniqueness_ratio", int_value(60)),  // ok
                  parameter("matcher.uniqueness_ratio", int_value(95)),  // refused by apply
                  parameter("use_sim_time", [] { msg::ParameterValue v; v.type(pt::PARAMETER_BOOL); v.bool_value(true); return v; }()),
                  parameter("no_such", double_value(1.0))});
  const auto res = set->call(req, 5s);
  ASSERT_TRUE(res.has_value());
  ASSERT_EQ(res->results().size(), 8u);
  const std::vector<bool> ok = {true, false, false, false, true, false, false, false};
  for (size_t i = 0; i < ok.size(); ++i) {
    EXPECT_EQ(res->results()[i].successful(), ok[i]) << i << ": " << res->results()[i].reason();
    EXPECT_EQ(res->results()[i].reason().empty(), ok[i]) << i;
  }
  EXPECT_NE(res->results()[2].reason().find("2.0"), std::string::npos) << res->results()[2].reason();
  EXPECT_NE(res->results()[7].reason().find("not declared"), std::string::npos);
  EXPECT_EQ(rate_, 2.0);
  EXPECT_EQ(ratio_, 95) << "apply saw 95 and refused it";
  EXPECT_EQ(std::get<int64_t>(*params_->get("matcher.uniqueness_ratio")), 60) << "a refused value is not kept";
  EXPECT_EQ(std::get<double>(*params_->get("preview_rate_hz")), 2.0);
}

TEST_F(ParametersTest, GetListDescribeTypes) {
  auto get = client<srv::GetParameters>("get_parameters");
  rcl_interfaces::srv::dds_::GetParameters_Request_ gr;
  gr.names({"preview_rate_hz", "nope", "matcher.uniqueness_ratio"});
  const auto g = get->call(gr, 5s);
  ASSERT_TRUE(g.has_value());
  ASSERT_EQ(g->values().size(), 3u);
  EXPECT_EQ(g->values()[0].type(), pt::PARAMETER_DOUBLE);
  EXPECT_EQ(g->values()[0].double_value(), 0.0);
  EXPECT_EQ(g->values()[1].type(), pt::PARAMETER_NOT_SET);
  EXPECT_EQ(g->values()[2].integer_value(), 50);

  auto list = client<srv::ListParameters>("list_parameters");
  rcl_interfaces::srv::dds_::ListParameters_Request_ lr;
  auto l = list->call(lr, 5s);
  ASSERT_TRUE(l.has_value());
  EXPECT_EQ(l->result().names(), (std::vector<std::string>{"fallback_to_prior", "matcher.uniqueness_ratio",
                                                            "preview_rate_hz", "use_sim_time"}));
  EXPECT_EQ(l->result().prefixes(), std::vector<std::string>{"matcher"});
  lr.depth(1);  // top level only
  l = list->call(lr, 5s);
  ASSERT_TRUE(l.has_value());
  EXPECT_EQ(l->result().names().size(), 3u);
  lr.prefixes({"matcher"});
  l = list->call(lr, 5s);
  ASSERT_TRUE(l.has_value());
  EXPECT_EQ(l->result().names(), std::vector<std::string>{"matcher.uniqueness_ratio"});

  auto describe = client<srv::DescribeParameters>("describe_parameters");
  rcl_interfaces::srv::dds_::DescribeParameters_Request_ dr;
  dr.names({"preview_rate_hz", "matcher.uniqueness_ratio", "use_sim_time"});
  const auto d = describe->call(dr, 5s);
  ASSERT_TRUE(d.has_value());
  ASSERT_EQ(d->descriptors().size(), 3u);
  ASSERT_EQ(d->descriptors()[0].floating_point_range().size(), 1u);
  EXPECT_EQ(d->descriptors()[0].floating_point_range()[0].to_value(), 30.0);
  EXPECT_TRUE(d->descriptors()[0].integer_range().empty());
  ASSERT_EQ(d->descriptors()[1].integer_range().size(), 1u);
  EXPECT_EQ(d->descriptors()[1].integer_range()[0].step(), 5u);
  EXPECT_TRUE(d->descriptors()[2].read_only());

  auto types = client<srv::GetParameterTypes>("get_parameter_types");
  rcl_interfaces::srv::dds_::GetParameterTypes_Request_ tr;
  tr.names({"fallback_to_prior", "x"});
  const auto t = types->call(tr, 5s);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->types(), (std::vector<uint8_t>{pt::PARAMETER_BOOL, pt::PARAMETER_NOT_SET}));
}

TEST_F(ParametersTest, AtomicSetIsAllOrNothing) {
  auto set = client<srv::SetParametersAtomically>("set_parameters_atomically");
  rcl_interfaces::srv::dds_::SetParametersAtomically_Request_ req;
  req.parameters({parameter("preview_rate_hz", double_value(5.0)), parameter("matcher.uniqueness_ratio", int_value(95))});
  auto res = set->call(req, 5s);
  ASSERT_TRUE(res.has_value());
  EXPECT_FALSE(res->result().successful());
  EXPECT_EQ(std::get<double>(*params_->get("preview_rate_hz")), 0.0) << "rolled back";
  EXPECT_EQ(rate_, 0.0) << "the rollback re-applied the old value";
  req.parameters({parameter("preview_rate_hz", double_value(5.0)), parameter("matcher.uniqueness_ratio", int_value(40))});
  res = set->call(req, 5s);
  ASSERT_TRUE(res.has_value());
  EXPECT_TRUE(res->result().successful()) << res->result().reason();
  EXPECT_EQ(rate_, 5.0);
  EXPECT_EQ(ratio_, 40);
}

TEST(Parameters, BadDeclarationsThrow) {
  auto participant = test::test_participant(test::test_domain(100, 100), "param_test2");
  core::Context node("n", "/flexstereo_test", participant, ConfigNode());
  core::ParameterServer p(node);
  auto ok = [](double) { return std::string(); };
  EXPECT_THROW(p.declare_double("x", 5.0, "", {0.0, 1.0, 0.0}, ok), std::invalid_argument) << "initial out of range";
  EXPECT_THROW(p.declare_double("use_sim_time", 0.0, "", {0.0, 1.0, 0.0}, ok), std::invalid_argument) << "twice";
  p.declare_double("x", 0.5, "", {0.0, 1.0, 0.25}, ok);
  EXPECT_FALSE(p.set("x", double_value(0.6)).successful()) << "off the step";
  EXPECT_TRUE(p.set("x", double_value(0.75)).successful());
  EXPECT_TRUE(p.set("x", double_value(1.0)).successful());
}

// The ROS 2 parameter services of a live stage over DDS, as the bridge's parameters capability uses
// them: the real vision_pose component on one participant, a tool on another (found by discovery, as
// the bridge is) lists, describes, reads and sets its parameters; a value outside the declared range,
// one the stage's own checks refuse, or one of the wrong type is answered unsuccessful with the reason
// and changes nothing. (tests/integration/test_live_parameters.cpp sets depth and vision parameters
// from the stages' own participant.)
#include <gtest/gtest.h>

#include <filesystem>

#include "bridge_test_env.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/services.hpp"
#include "flexstereo/vision/components.hpp"

using namespace flexstereo;
using namespace std::chrono_literals;

namespace {

msg::Parameter parameter(const std::string& name, const core::ParameterValue& v) {
  msg::Parameter p;
  p.name(name);
  p.value(core::to_msg(v));
  return p;
}

}  // namespace

TEST(LiveParameters, VisionStageServesRosParameterServicesOverDds) {
  const int domain = flexstereo::test::test_domain(150, 40);
  auto stage_dds = flexstereo::test::test_participant(domain, "stage_test");
  auto tool_dds = flexstereo::test::test_participant(domain, "tool_test");
  const std::string dir = ::testing::TempDir() + "live_parameters_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  vision::register_vision_components();
  core::Context stage("vision", "/live_test", stage_dds, ConfigNode::load_string(bridge::test::rig_params(dir), "vision params"));
  auto component = core::ComponentRegistry::instance().create("vision_pose", stage);
  core::Context tool("tool", "/live_test", tool_dds, ConfigNode());
  auto list = tool.create_client<srv::ListParameters>("/live_test/vision/list_parameters");
  auto describe = tool.create_client<srv::DescribeParameters>("/live_test/vision/describe_parameters");
  auto get = tool.create_client<srv::GetParameters>("/live_test/vision/get_parameters");
  auto set = tool.create_client<srv::SetParameters>("/live_test/vision/set_parameters");
  for (core::ServiceClientBase* c : std::initializer_list<core::ServiceClientBase*>{list.get(), describe.get(), get.get(), set.get()})
    ASSERT_TRUE(c->wait_for_service(10s)) << c->service_name();

  const auto names = list->call({}, 5s);
  ASSERT_TRUE(names);
  const auto& n = names->result().names();
  for (const char* want : {"gate.k", "quality.min_matches", "ransac.max_iterations", "max_stamp_skew_s"})
    EXPECT_NE(std::find(n.begin(), n.end(), want), n.end()) << want;

  rcl_interfaces::srv::dds_::DescribeParameters_Request_ dreq;
  dreq.names({"gate.k"});
  const auto d = describe->call(dreq, 5s);
  ASSERT_TRUE(d && d->descriptors().size() == 1);
  ASSERT_EQ(d->descriptors()[0].floating_point_range().size(), 1u);
  EXPECT_EQ(d->descriptors()[0].floating_point_range()[0].from_value(), 0.1);
  EXPECT_EQ(d->descriptors()[0].floating_point_range()[0].to_value(), 100.0);

  auto value_of = [&](const std::string& name) -> std::optional<core::ParameterValue> {
    rcl_interfaces::srv::dds_::GetParameters_Request_ req;
    req.names({name});
    const auto r = get->call(req, 5s);
    if (!r || r->values().size() != 1) return std::nullopt;
    return core::from_msg(r->values()[0]);
  };
  auto set_one = [&](const msg::Parameter& p) {
    rcl_interfaces::srv::dds_::SetParameters_Request_ req;
    req.parameters({p});
    const auto r = set->call(req, 5s);
    EXPECT_TRUE(r && r->results().size() == 1);
    return r && r->results().size() == 1 ? r->results()[0] : msg::SetParametersResult();
  };
  EXPECT_EQ(value_of("gate.k"), core::ParameterValue(4.0));
  EXPECT_TRUE(set_one(parameter("gate.k", 3.0)).successful());
  EXPECT_EQ(value_of("gate.k"), core::ParameterValue(3.0));

  struct Refusal {
    msg::Parameter p;
    std::string reason;
  };
  for (const auto& r : {Refusal{parameter("gate.k", 500.0), "outside [0.1, 100]"},
                        Refusal{parameter("gate.k", 5.0), "prior_band_k must be >= gate.k"},
                        Refusal{parameter("gate.k", int64_t(3)), "integer"},
                        Refusal{parameter("quality.min_matches", int64_t(10)), "min_matches must be >= quality.min_inliers"},
                        Refusal{parameter("no.such", 1.0), "no.such"}}) {
    SCOPED_TRACE(r.p.name());
    const auto res = set_one(r.p);
    EXPECT_FALSE(res.successful());
    EXPECT_NE(res.reason().find(r.reason), std::string::npos) << res.reason();
  }
  EXPECT_EQ(value_of("gate.k"), core::ParameterValue(3.0)) << "every refusal left it unchanged";
  EXPECT_EQ(value_of("quality.min_matches"), core::ParameterValue(int64_t(40)));
  tool.stop();
  stage.stop();
  std::filesystem::remove_all(dir);
}

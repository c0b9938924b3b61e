// Live parameters of the real stereo_depth and vision_pose components, set and read over DDS the way
// `ros2 param set/get` does (rcl_interfaces services, rmw_fastrtps's convention): an accepted change is
// kept and reported back, an out-of-range or unknown one is refused with a reason and changes nothing.
#include <gtest/gtest.h>

#include "dds_participant.hpp"
#include "flexstereo/core/component.hpp"
#include "flexstereo/core/parameters.hpp"
#include "flexstereo/core/services.hpp"

namespace flexstereo::depth {
void register_depth_components();
}
namespace flexstereo::vision {
void register_vision_components();
}

using namespace flexstereo;
using namespace std::chrono_literals;
namespace pt = msg::ParameterType;

namespace {

msg::Parameter parameter(const std::string& name, uint8_t type, double d, int64_t i) {
  msg::Parameter p;
  p.name(name);
  p.value().type(type);
  p.value().double_value(d);
  p.value().integer_value(i);
  return p;
}

struct LiveNode {
  std::unique_ptr<core::Context> ctx;
  std::unique_ptr<core::Component> component;
};

void check_node(core::Context& caller, const std::string& node, const msg::Parameter& good, const msg::Parameter& bad) {
  SCOPED_TRACE(node);
  auto set = caller.create_client<srv::SetParameters>(node + "/set_parameters");
  auto get = caller.create_client<srv::GetParameters>(node + "/get_parameters");
  ASSERT_TRUE(set->wait_for_service(10s));
  ASSERT_TRUE(get->wait_for_service(10s));
  rcl_interfaces::srv::dds_::SetParameters_Request_ req;
  req.parameters({good, bad, parameter("no_such_parameter", pt::PARAMETER_DOUBLE, 1.0, 0)});
  const auto res = set->call(req, 10s);
  ASSERT_TRUE(res.has_value());
  ASSERT_EQ(res->results().size(), 3u);
  EXPECT_TRUE(res->results()[0].successful()) << res->results()[0].reason();
  EXPECT_FALSE(res->results()[1].successful());
  EXPECT_FALSE(res->results()[1].reason().empty());
  EXPECT_FALSE(res->results()[2].successful());
  rcl_interfaces::srv::dds_::GetParameters_Request_ gr;
  gr.names({good.name()});
  const auto g = get->call(gr, 10s);
  ASSERT_TRUE(g.has_value());
  ASSERT_EQ(g->values().size(), 1u);
  EXPECT_EQ(g->values()[0].type(), good.value().type());
  if (good.value().type() == pt::PARAMETER_DOUBLE) {
    EXPECT_EQ(g->values()[0].double_value(), good.value().double_value());
  } else {
    EXPECT_EQ(g->values()[0].integer_value(), good.value().integer_value());
  }
}

}  // namespace

TEST(LiveParameters, DepthAndVisionComponentsTakeCheckedChangesOverDds) {
  auto participant = test::test_participant(test::test_domain(100, 100), "live_parameters");
  depth::register_depth_components();
  vision::register_vision_components();
  const std::string src = FLEXSTEREO_SOURCE_DIR;
  std::vector<LiveNode> nodes;
  for (const auto& [type, name, params] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"stereo_depth", "depth", "depth_file: " + src + "/bringup/params/depth.yaml"},
           {"vision_pose", "vision", "vision_file: " + src + "/bringup/params/vision.yaml"}}) {
    LiveNode n;
    n.ctx = std::make_unique<core::Context>(name, "/flexstereo_live", participant, ConfigNode::load_string(params, "test"));
    n.component = core::ComponentRegistry::instance().create(type, *n.ctx);
    nodes.push_back(std::move(n));
  }
  core::Context caller("caller", "/flexstereo_live", participant, ConfigNode());
  check_node(caller, "/flexstereo_live/depth", parameter("preview_jpeg_quality", pt::PARAMETER_INTEGER, 0, 55),
             parameter("preview_jpeg_quality", pt::PARAMETER_INTEGER, 0, 101));
  check_node(caller, "/flexstereo_live/vision", parameter("gate.k", pt::PARAMETER_DOUBLE, 3.5, 0),  // <= prior_band_k
             parameter("ransac.threshold_rad", pt::PARAMETER_DOUBLE, -1.0, 0));
  caller.stop();
  for (auto& n : nodes) n.ctx->stop();
}

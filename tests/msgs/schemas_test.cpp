// The compiled-in ros2msg schemas: every type has one, it starts with the type's own .msg text and
// carries each dependency exactly once (what Foxglove / MCAP readers need to decode CDR).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "flexstereo_msgs/msg_dir.hpp"
#include "flexstereo_msgs/ros2msg_schemas.hpp"
#include "msgs_types.hpp"

namespace {

std::string read(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

// Foxglove's advertiseServices takes a service's request and response schemas apart.
TEST(Ros2MsgSchemas, EachServiceHasARequestAndAResponseSchema) {
  const std::string trigger = flexstereo_msgs::ros2msg_schema("std_srvs/srv/Trigger_Response");
  EXPECT_NE(trigger.find("bool success"), std::string::npos);
  EXPECT_EQ(trigger.find("---"), std::string::npos);
  const std::string get = flexstereo_msgs::ros2msg_schema("rcl_interfaces/srv/GetParameters_Response");
  EXPECT_EQ(count(get, "MSG: rcl_interfaces/ParameterValue\n"), 1u) << "its dependency, once";
  ASSERT_NE(flexstereo_msgs::ros2msg_schema("std_srvs/srv/Trigger_Request"), nullptr);
  EXPECT_EQ(std::string(flexstereo_msgs::ros2msg_schema("std_srvs/srv/Trigger_Request")).find("bool"), std::string::npos);
}

TEST(Ros2MsgSchemas, EveryTypeHasItsOwnTextFirst) {
  std::vector<std::string> names;
#define MSGS_NAME(T, PST, NAME) names.push_back(NAME);
  MSGS_FOR_EACH_TYPE(MSGS_NAME)
#undef MSGS_NAME
  std::size_t message_types = 0;
  for (const std::string& t : flexstereo_msgs::ros2msg_types()) message_types += t.find("/msg/") != std::string::npos;
  EXPECT_EQ(message_types, names.size());
  for (const std::string& n : names) {
    const char* schema = flexstereo_msgs::ros2msg_schema(n);
    ASSERT_NE(schema, nullptr) << n;
    const auto slash = n.find('/');
    const std::string pkg = n.substr(0, slash), name = n.substr(slash + 1);
    std::string path = std::string(flexstereo_msgs::kMsgDir) + "/" + pkg + "/msg/" + name + ".msg";
    if (pkg == "rmw_dds_common" && std::string(flexstereo_msgs::kRosDistroGid) == "humble")
      path = std::string(flexstereo_msgs::kMsgDir) + "/humble/" + pkg + "/msg/" + name + ".msg";
    const std::string own = read(path);
    ASSERT_FALSE(own.empty()) << path;
    EXPECT_EQ(std::string(schema).substr(0, own.size()), own) << n;
    EXPECT_EQ(flexstereo_msgs::ros2msg_schema(pkg + "/msg/" + name), schema) << "both spellings resolve";
  }
}

TEST(Ros2MsgSchemas, DependenciesAppearOnceWithDelimiter) {
  const std::string s = flexstereo_msgs::ros2msg_schema("flexstereo_msgs/msg/StereoImagePair");
  const std::string delim = std::string(80, '=') + "\nMSG: ";
  // Named as the fields reference them (pkg/Name), which is what @foxglove/rosmsg resolves.
  for (const char* dep : {"std_msgs/Header", "builtin_interfaces/Time", "sensor_msgs/Image",
                          "sensor_msgs/CameraInfo", "sensor_msgs/RegionOfInterest"})
    EXPECT_EQ(count(s, delim + dep + "\n"), 1u) << dep;
  EXPECT_EQ(count(s, delim), 5u);
  EXPECT_EQ(flexstereo_msgs::ros2msg_schema("no_such_msgs/msg/Nope"), nullptr);
  // A type without dependencies is just its .msg text.
  EXPECT_EQ(count(flexstereo_msgs::ros2msg_schema("builtin_interfaces/Time"), delim), 0u);
}

}  // namespace

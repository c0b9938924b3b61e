#pragma once
// Complete ROS 2 message definitions ("ros2msg" encoding, as rosbag2/MCAP and Foxglove's schemaEncoding
// "ros2msg" expect) of every type in flexstereo_msgs, compiled in from idl/*/msg/*.msg.
#include <string>
#include <string_view>
#include <vector>

namespace flexstereo_msgs {

/// The .msg text of `ros_type` ("sensor_msgs/msg/Imu" or "sensor_msgs/Imu") followed by each dependency
/// (a line of 80 '=', "MSG: pkg/Name" as fields name it, its text). nullptr if the type is not compiled in.
const char* ros2msg_schema(std::string_view ros_type);

/// Every type ros2msg_schema() knows, as "pkg/msg/Name", sorted.
std::vector<std::string> ros2msg_types();

}  // namespace flexstereo_msgs

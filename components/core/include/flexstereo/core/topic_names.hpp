#pragma once
// ROS 2 topic naming on the DDS wire: ROS `/a/b` is DDS `rt/a/b` (docs/messages.md).
#include <string>

namespace flexstereo::core {

/// Validates a fully qualified ROS 2 topic name (`/ns/name`, [A-Za-z0-9_/], no `//`, no trailing `/`,
/// no token starting with a digit) and returns the DDS topic name. Throws std::invalid_argument.
std::string to_dds_topic(const std::string& ros_topic);
/// Inverse of to_dds_topic for `rt/` names; returns empty for non-ROS topics.
std::string to_ros_topic(const std::string& dds_topic);
/// Resolves a relative name against a namespace (`imu` in `/flexstereo` -> `/flexstereo/imu`).
std::string resolve_topic(const std::string& ns, const std::string& name);

}  // namespace flexstereo::core

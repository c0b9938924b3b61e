#include "flexstereo/core/topic_names.hpp"

#include <cctype>
#include <stdexcept>

namespace flexstereo::core {

std::string to_dds_topic(const std::string& ros_topic) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("invalid ROS 2 topic name '" + ros_topic + "': " + why);
  };
  if (ros_topic.size() < 2 || ros_topic.front() != '/') throw bad("must be absolute (start with '/')");
  if (ros_topic.back() == '/') throw bad("must not end with '/'");
  bool token_start = true;
  for (size_t i = 1; i < ros_topic.size(); ++i) {
    const char c = ros_topic[i];
    if (c == '/') {
      if (token_start) throw bad("empty token ('//')");
      token_start = true;
      continue;
    }
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) throw bad("only [A-Za-z0-9_/] allowed");
    if (token_start && std::isdigit(static_cast<unsigned char>(c))) throw bad("a token must not start with a digit");
    token_start = false;
  }
  return "rt" + ros_topic;
}

std::string to_ros_topic(const std::string& dds_topic) {
  if (dds_topic.rfind("rt/", 0) != 0) return {};
  return dds_topic.substr(2);
}

std::string resolve_topic(const std::string& ns, const std::string& name) {
  if (!name.empty() && name.front() == '/') return name;
  std::string base = ns.empty() ? "/" : ns;
  if (base.back() != '/') base += '/';
  return base + name;
}

}  // namespace flexstereo::core

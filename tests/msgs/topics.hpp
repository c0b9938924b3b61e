#pragma once
// Topic names of the round-trip test: <prefix>/ping/<pkg>_<Name> (test -> peer) and .../pong/... back.
#include <string>

namespace msgs_test {
inline std::string topic_name(const std::string& prefix, const char* dir, std::string ros_name) {
  for (char& c : ros_name)
    if (c == '/') c = '_';
  return "rt/" + prefix + "/" + dir + "/" + ros_name;
}
}  // namespace msgs_test

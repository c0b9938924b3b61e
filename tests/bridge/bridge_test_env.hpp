#pragma once
// Shared setup of the component tests: a free TCP port and the bridge parameters (participants and
// domains: tests/common/dds_participant.hpp).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "dds_participant.hpp"
#include "flexstereo/core/component.hpp"

namespace flexstereo::bridge::test {

/// A port the kernel just handed out (closed again: the bridge binds it right after).
inline uint16_t free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

inline ConfigNode bridge_params(uint16_t port, const std::string& extra = "") {
  return ConfigNode::load_string("address: 127.0.0.1\nport: " + std::to_string(port) +
                                     "\ntopics: ['/bridge_test/.*']\ngraph_poll_period_s: 0.1\n" + extra,
                                 "test params");
}

}  // namespace flexstereo::bridge::test

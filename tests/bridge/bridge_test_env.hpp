#pragma once
// Shared setup of the component tests: a free TCP port, the bridge parameters and a rig for the stages
// (participants and domains: tests/common/dds_participant.hpp).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "dds_participant.hpp"
#include "flexstereo/common/baseline_prior.hpp"
#include "flexstereo/common/camera.hpp"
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

/// The paper's rig and a prior at rest (3 m along -y) written to `dir`: the `prior:` and `sensor:`
/// parameters of the filter or vision_pose, which then need no latched prior on DDS.
inline std::string rig_params(const std::string& dir) {
  BaselinePrior prior;
  prior.T_mu = Pose(Quat::Identity(), Vec3(0.0, -3.0, 0.0134));
  prior.sigma << 0.033, 1.2e-4, 2.3e-4, 3e-4, 3e-3, 0.05;
  prior.save(dir + "/prior.yaml");
  StereoRig::paper_default().save(dir + "/sensor.yaml");
  return "prior: " + dir + "/prior.yaml\nsensor: " + dir + "/sensor.yaml\n";
}

}  // namespace flexstereo::bridge::test

#pragma once
// DDS tests: a participant of this test process on a domain of its own. ctest runs test processes in
// parallel (and other runs share the machine), so each picks `base + pid % span`. Fast DDS's default
// port mapping (7400 + 250 * domain + ...) only has room for domains 0..232.
#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "flexstereo/core/participant.hpp"
#include "flexstereo/core/qos.hpp"

namespace flexstereo::test {

/// The shipped QoS profiles (bringup/qos/flexstereo_qos.xml).
inline std::string bringup_qos_file() { return std::string(FLEXSTEREO_SOURCE_DIR) + "/bringup/qos/flexstereo_qos.xml"; }

/// A domain in [base, base + span) chosen by this process's pid.
inline int test_domain(int base, int span) {
  if (base < 0 || span < 1 || base + span - 1 > 232) throw std::invalid_argument("test domains must lie in 0..232");
  return base + static_cast<int>(::getpid() % span);
}

inline std::shared_ptr<core::QosLibrary> load_qos(const std::string& file = bringup_qos_file()) {
  auto qos = std::make_shared<core::QosLibrary>();
  qos->load(file);
  return qos;
}

/// A participant named `name` on `domain` with the profiles of `qos_file`.
inline std::shared_ptr<core::Participant> test_participant(int domain, const std::string& name,
                                                           const std::string& qos_file = bringup_qos_file()) {
  core::ParticipantOptions po;
  po.domain_id = domain;
  po.name = name;
  return std::make_shared<core::Participant>(po, load_qos(qos_file));
}

/// Child `flexstereo` processes started after this call join `domain` (ROS_DOMAIN_ID), like a ground
/// station and the aircraft on one domain.
inline void export_domain(int domain) { ::setenv("ROS_DOMAIN_ID", std::to_string(domain).c_str(), 1); }

}  // namespace flexstereo::test

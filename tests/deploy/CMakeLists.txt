# Networked deployment (docs/deployment.md). The network suite (podman containers on network namespaces: plain,
# Discovery Server, 20 % loss, restarts, DDS-Security) is scripts/test-deploy.sh, run by scripts/test.sh
# as its own suite, alone, since its latency and recovery checks should not share the CPU with ctest -j2.
# It uses the probe below. The unit test checks the link profiles as Fast DDS parses them.
add_executable(deploy_ground_probe ground_probe.cpp)
target_link_libraries(deploy_ground_probe PRIVATE flexstereo_core CLI11::CLI11)

flexstereo_add_gtest(deploy_link_profiles_test
  SOURCES test_link_profiles.cpp
  DEPS flexstereo_core
  LABELS deploy)

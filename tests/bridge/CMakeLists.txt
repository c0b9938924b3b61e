# Foxglove bridge: the protocol library against a websocketpp client and its protocol state without
# sockets (test_bridge), and the component over real DDS with real stages (filter, vision_pose) against
# a websocketpp client and the reference Node.js client (test_bridge_component; npm install of js/ in
# the build tree at test time, skipped when offline).
flexstereo_add_gtest(test_bridge
  SOURCES test_server.cpp test_sessions.cpp
  DEPS flexstereo_bridge
  TIMEOUT 60 LABELS bridge)
# test_sessions.cpp tests the library's protocol state without sockets (its private headers).
target_include_directories(test_bridge PRIVATE ${PROJECT_SOURCE_DIR}/components/bridge/src)

if(TARGET flexstereo_bridge_components)
  flexstereo_add_gtest(test_bridge_component
    SOURCES test_bridge_component.cpp test_bridge_js.cpp test_live_parameters.cpp
    DEPS flexstereo_bridge_components flexstereo_filter_components flexstereo_vision_components flexstereo_test_support nlohmann_json::nlohmann_json
    TIMEOUT 120 LABELS bridge)
  # the component's DDS side (bridge_services.hpp) is tested directly too
  target_include_directories(test_bridge_component PRIVATE ${PROJECT_SOURCE_DIR}/components/bridge/component)
  target_compile_definitions(test_bridge_component PRIVATE
    FLEXSTEREO_BRIDGE_JS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/js"
    FLEXSTEREO_BRIDGE_JS_WORK="${CMAKE_CURRENT_BINARY_DIR}/js")
endif()

# publish() cost to reading / stalled clients and loopback latency (docs/performance.md).
flexstereo_add_benchmark(bench_bridge SOURCES bench_bridge.cpp DEPS flexstereo_bridge nlohmann_json::nlohmann_json)

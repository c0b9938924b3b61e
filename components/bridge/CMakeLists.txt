# flexstereo_bridge: Foxglove WebSocket protocol server over websocketpp (Boost.Asio), no DDS inside.
# docs/bridge.md
find_package(Boost REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
flexstereo_add_library(flexstereo_bridge
  SOURCES src/server.cpp src/protocol.cpp
  DEPS nlohmann_json::nlohmann_json Boost::system Threads::Threads)

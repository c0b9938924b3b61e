# flexstereo_bridge: Foxglove WebSocket protocol server over websocketpp (Boost.Asio), no DDS inside.
# docs/bridge.md
find_package(Boost REQUIRED COMPONENTS system)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # wss:// (Boost.Asio SSL under websocketpp's asio_tls config)
flexstereo_add_library(flexstereo_bridge
  SOURCES src/server.cpp src/protocol.cpp src/auth.cpp src/transport.cpp src/sessions.cpp src/channels.cpp
          src/client_publish.cpp src/service_calls.cpp src/parameters.cpp src/connection_graph.cpp
  DEPS nlohmann_json::nlohmann_json Boost::system OpenSSL::SSL OpenSSL::Crypto Threads::Threads)

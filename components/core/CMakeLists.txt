# flexstereo_core: the DDS component runtime (participant, QoS profiles, typed endpoints, executors,
# components registry, launcher). Stage libraries never link it; only components/*/component does.
find_package(tinyxml2 REQUIRED)
flexstereo_add_library(flexstereo_core
  SOURCES src/diagnostics.cpp src/convert.cpp src/rig_source.cpp src/topic_names.cpp src/executor.cpp src/qos.cpp src/participant.cpp src/endpoints.cpp
          src/component.cpp src/shutdown.cpp src/launch.cpp src/lockstep.cpp src/raw_topic.cpp src/topic_graph.cpp src/service.cpp src/parameters.cpp
  DEPS flexstereo_common flexstereo_msgs opencv_core fastrtps fastcdr spdlog::spdlog tinyxml2::tinyxml2 Threads::Threads)

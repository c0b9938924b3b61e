# foxglove_bridge component (DDS adapter over flexstereo_bridge). Added after components/core.
add_library(flexstereo_bridge_components STATIC foxglove_bridge.cpp bridge_services.cpp bridge_parameters.cpp
            bridge_publish.cpp)
target_link_libraries(flexstereo_bridge_components PUBLIC flexstereo_core flexstereo_bridge)
target_include_directories(flexstereo_bridge_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

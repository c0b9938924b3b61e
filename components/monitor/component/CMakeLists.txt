# monitor component, `flexstereo monitor` and `flexstereo health` (DDS adapters over flexstereo_monitor). Added after core.
add_library(flexstereo_monitor_components STATIC monitor.cpp monitor_cli.cpp health_cli.cpp)
target_link_libraries(flexstereo_monitor_components PUBLIC flexstereo_core flexstereo_monitor CLI11::CLI11)
target_include_directories(flexstereo_monitor_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

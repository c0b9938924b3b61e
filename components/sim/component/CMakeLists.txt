# DDS adapters of the simulator stage (thin: the work is in flexstereo_sim / flexstereo_dataset).
add_library(flexstereo_sim_components STATIC sensor_publishers.cpp dataset_player.cpp live_sim.cpp)
target_link_libraries(flexstereo_sim_components PUBLIC flexstereo_core flexstereo_sim flexstereo_dataset)
target_include_directories(flexstereo_sim_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

# mcap_recorder / mcap_player components and `flexstereo mcap play` (DDS adapters over flexstereo_record).
add_library(flexstereo_record_components STATIC mcap_recorder.cpp mcap_player.cpp play_cli.cpp)
target_link_libraries(flexstereo_record_components PUBLIC flexstereo_core flexstereo_record CLI11::CLI11)
target_include_directories(flexstereo_record_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

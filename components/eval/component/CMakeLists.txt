# `flexstereo eval` (its --mcap reads recorded DDS samples, so it links the message types).
add_library(flexstereo_eval_components STATIC eval_cli.cpp flown_recording.cpp)
target_include_directories(flexstereo_eval_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexstereo_eval_components PUBLIC flexstereo_core flexstereo_eval flexstereo_record CLI11::CLI11)
target_include_directories(flexstereo_eval_components PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

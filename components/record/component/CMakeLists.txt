# mcap_recorder component (DDS adapter over flexstereo_record). Added after components/core.
add_library(flexstereo_record_components STATIC mcap_recorder.cpp)
target_link_libraries(flexstereo_record_components PUBLIC flexstereo_core flexstereo_record)

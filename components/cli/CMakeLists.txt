# The `flexstereo` executable: CLI11 front end over the stage libraries and the DDS components.
add_executable(flexstereo main.cpp stages.cpp)
target_include_directories(flexstereo PRIVATE include)
target_link_libraries(flexstereo PRIVATE
  flexstereo_core CLI11::CLI11
  flexstereo_sim_components flexstereo_vision_components flexstereo_filter_components
  flexstereo_depth_components flexstereo_calib_components flexstereo_eval_components flexstereo_record_components
  flexstereo_bridge_components flexstereo_monitor_components flexstereo_sync_components
  flexstereo_sim_app flexstereo_calib_app flexstereo_vision_app flexstereo_depth_app flexstereo_eval flexstereo_record_app)
set_target_properties(flexstereo PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
install(TARGETS flexstereo RUNTIME DESTINATION bin)
# The data the binary finds at run time (flexstereo/common/data_dir.hpp): <prefix>/share/flexstereo.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/bringup DESTINATION share/flexstereo)
install(FILES ${PROJECT_SOURCE_DIR}/tools/plot_eval.py DESTINATION share/flexstereo/tools)

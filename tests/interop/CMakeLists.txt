# Interop with Cyclone DDS: a C peer built by idlc from the same IDL (final structs, XCDR1) talks to
# Fast DDS over loopback in both directions (see interop_cyclone_test.cpp).
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(WARNING "Cyclone DDS not found: tests/interop skipped (apt install cyclonedds-dev cyclonedds-tools)")
  return()
endif()
find_package(GTest REQUIRED)

# Every IDL goes through idlc (also proves Cyclone accepts all of it); mirrored tree like fastddsgen's.
set(cyclone_idls "")
foreach(idl ${FLEXSTEREO_IDL_FILES})
  list(APPEND cyclone_idls ${FLEXSTEREO_IDL_DIR}/${idl})
endforeach()
idlc_generate(TARGET interop_cyclone_types FILES ${cyclone_idls} BASE_DIR ${FLEXSTEREO_IDL_DIR}
              INCLUDES ${FLEXSTEREO_IDL_DIR} DEFAULT_EXTENSIBILITY final)

add_executable(interop_cyclone_peer cyclone_peer.c)
target_link_libraries(interop_cyclone_peer PRIVATE interop_cyclone_types CycloneDDS::ddsc)
target_compile_options(interop_cyclone_peer PRIVATE -Wno-pedantic)  # idlc output is not ours

add_executable(interop_cyclone_test interop_cyclone_test.cpp)
target_link_libraries(interop_cyclone_test PRIVATE msgs_test_support GTest::gtest)
target_compile_definitions(interop_cyclone_test PRIVATE CYCLONE_PEER_PATH="$<TARGET_FILE:interop_cyclone_peer>")
add_dependencies(interop_cyclone_test interop_cyclone_peer)
# One ctest entry: one Cyclone peer and one discovery for all cases.
add_test(NAME interop_cyclone COMMAND interop_cyclone_test)
set_tests_properties(interop_cyclone PROPERTIES TIMEOUT 120 LABELS "dds;interop")

# ros_discovery_info from our runtime, read by Cyclone (what `ros2 node list` on rmw_cyclonedds needs).
add_executable(interop_graph_test interop_graph_test.cpp)
target_link_libraries(interop_graph_test PRIVATE flexstereo_core flexstereo_test_support msgs_test_support GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(interop_graph_test PRIVATE CYCLONE_PEER_PATH="$<TARGET_FILE:interop_cyclone_peer>"
                           FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           INTEROP_QOS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/qos_loopback.xml")
add_dependencies(interop_graph_test interop_cyclone_peer)
add_test(NAME interop_graph COMMAND interop_graph_test)
set_tests_properties(interop_graph PROPERTIES TIMEOUT 120 LABELS "dds;interop")

# ROS 2 services across vendors: a Cyclone client with rmw_cyclonedds's request header (its wire layout
# in rmw_cyclonedds/Trigger_wire.idl, a types library of its own: the type names are the plain ones')
# and a Fast DDS client call the real baseline_filter's ~/reset.
idlc_generate(TARGET interop_cyclone_service_types FILES ${CMAKE_CURRENT_SOURCE_DIR}/rmw_cyclonedds/Trigger_wire.idl
              DEFAULT_EXTENSIBILITY final)
add_executable(interop_cyclone_service_client cyclone_service_client.c)
target_link_libraries(interop_cyclone_service_client PRIVATE interop_cyclone_service_types CycloneDDS::ddsc)
target_compile_options(interop_cyclone_service_client PRIVATE -Wno-pedantic)

add_executable(interop_services_test interop_services_test.cpp)
target_link_libraries(interop_services_test PRIVATE flexstereo_core flexstereo_filter_components flexstereo_test_support
                      msgs_test_support GTest::gtest GTest::gtest_main)
target_compile_definitions(interop_services_test PRIVATE CYCLONE_SERVICE_CLIENT_PATH="$<TARGET_FILE:interop_cyclone_service_client>"
                           FLEXSTEREO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           INTEROP_QOS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/qos_loopback.xml")
add_dependencies(interop_services_test interop_cyclone_service_client)
add_test(NAME interop_services COMMAND interop_services_test)
set_tests_properties(interop_services PROPERTIES TIMEOUT 120 LABELS "dds;interop")

# Round trip of every message type over real DDS between two processes (see msgs_roundtrip_test.cpp).
# The type list and the per-field fill()/diff() code are generated from idl/*/msg/*.msg at build time,
# so a new message is tested without editing anything here.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_package(GTest REQUIRED)

file(GLOB_RECURSE msg_files CONFIGURE_DEPENDS ${FLEXSTEREO_MSG_DIR}/*.msg)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_custom_command(
  OUTPUT ${gen_dir}/msgs_types.hpp ${gen_dir}/msgs_types.cpp
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gen_type_list.py ${FLEXSTEREO_IDL_DIR}
          ${FLEXSTEREO_ROS_DISTRO_GID} ${gen_dir}
  DEPENDS ${msg_files} ${FLEXSTEREO_IDL_DIR}/msg2idl.py ${CMAKE_CURRENT_SOURCE_DIR}/gen_type_list.py
  COMMENT "Generating the message type list for the round-trip test"
  VERBATIM)

# Shared with tests/interop: DDS helpers, fill/diff of every type, helper-process handling.
add_library(msgs_test_support STATIC ${gen_dir}/msgs_types.cpp)
target_include_directories(msgs_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${gen_dir})
target_link_libraries(msgs_test_support PUBLIC flexstereo_msgs)

add_executable(msgs_roundtrip_peer msgs_roundtrip_peer.cpp)
target_link_libraries(msgs_roundtrip_peer PRIVATE msgs_test_support)

# One ctest entry for the whole binary (not gtest_discover_tests): all types share one peer process and
# one discovery, which keeps the run at seconds instead of a peer start per test case.
add_executable(msgs_roundtrip_test msgs_roundtrip_test.cpp)
target_link_libraries(msgs_roundtrip_test PRIVATE msgs_test_support GTest::gtest)
target_compile_definitions(msgs_roundtrip_test PRIVATE MSGS_PEER_PATH="$<TARGET_FILE:msgs_roundtrip_peer>")
add_dependencies(msgs_roundtrip_test msgs_roundtrip_peer)
add_test(NAME msgs_roundtrip COMMAND msgs_roundtrip_test)
set_tests_properties(msgs_roundtrip PROPERTIES TIMEOUT 120 LABELS "dds;msgs")

# The compiled-in ros2msg schemas (in-process, no DDS).
flexstereo_add_gtest(msgs_schemas_test SOURCES schemas_test.cpp DEPS msgs_test_support TIMEOUT 60 LABELS msgs)

# The committed IDL must match the .msg files it is written from.
add_test(NAME msgs_idl_in_sync COMMAND Python3::Interpreter ${FLEXSTEREO_IDL_DIR}/msg2idl.py --check)
set_tests_properties(msgs_idl_in_sync PROPERTIES LABELS "msgs")

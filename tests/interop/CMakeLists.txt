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

# Type support for every message and service in idl/: fastddsgen runs at build time (nothing generated is
# committed) on each rosidl-style IDL, into a mirrored tree gen/<pkg>/{msg,srv}/dds_/, and everything is
# compiled into ONE library, `flexstereo_msgs`. Consumers:
#   #include "sensor_msgs/msg/dds_/Imu_.h"            // sensor_msgs::msg::dds_::Imu_
#   #include "sensor_msgs/msg/dds_/Imu_PubSubTypes.h" // sensor_msgs::msg::dds_::Imu_PubSubType
#   #include "flexstereo_msgs/ros2msg_schemas.hpp"    // ros2msg_schema("sensor_msgs/msg/Imu"): full text
#   #include "flexstereo_msgs/msg_dir.hpp"            // flexstereo_msgs::kMsgDir: the .msg files on disk
#   #include "std_srvs/srv/dds_/Trigger_PubSubTypes.h" // std_srvs::srv::dds_::Trigger_Request_PubSubType, ...
# The IDL itself is written from the .msg/.srv files by msg2idl.py (the test `msgs_idl_in_sync` checks it).
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# ros_discovery_info's Gid differs by ROS 2 distro: 16 bytes on Iron/Jazzy (idl/rmw_dds_common), 24 on
# Humble (idl/humble/rmw_dds_common). Same DDS type name, so only one can be linked.
set(FLEXSTEREO_ROS_DISTRO_GID "jazzy" CACHE STRING "rmw_dds_common Gid layout: jazzy (16 B) or humble (24 B)")
set_property(CACHE FLEXSTEREO_ROS_DISTRO_GID PROPERTY STRINGS jazzy humble)
if(NOT FLEXSTEREO_ROS_DISTRO_GID MATCHES "^(jazzy|humble)$")
  message(FATAL_ERROR "FLEXSTEREO_ROS_DISTRO_GID must be jazzy or humble, not '${FLEXSTEREO_ROS_DISTRO_GID}'")
endif()

# Where the ROS 2 .msg files live (<dir>/<pkg>/msg/<Name>.msg; humble/ for the Humble Gid). Schemas are also
# compiled in (ros2msg_schema() below), so run-time code needs this only to show or copy the files.
set(FLEXSTEREO_MSG_DIR "${CMAKE_CURRENT_SOURCE_DIR}" CACHE INTERNAL "ROS 2 .msg files of all flexstereo types")
set(FLEXSTEREO_IDL_DIR "${CMAKE_CURRENT_SOURCE_DIR}" CACHE INTERNAL "rosidl-style IDL root (also for idlc)")
set(FLEXSTEREO_GEN_DIR "${CMAKE_CURRENT_BINARY_DIR}/gen")

file(GLOB idls RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS */msg/dds_/*_.idl */srv/dds_/*_.idl)
set(humble_root ${CMAKE_CURRENT_SOURCE_DIR}/humble)
if(FLEXSTEREO_ROS_DISTRO_GID STREQUAL "humble")
  list(FILTER idls EXCLUDE REGEX "^rmw_dds_common/")
  file(GLOB humble_idls RELATIVE ${humble_root} CONFIGURE_DEPENDS ${humble_root}/*/msg/dds_/*_.idl)
endif()
set(FLEXSTEREO_IDL_FILES "${idls}" CACHE INTERNAL "IDL files (relative to FLEXSTEREO_IDL_DIR) compiled in")

set(gen_sources "")
# All IDLs of one root in one fastddsgen run (cmake/fastddsgen_batch.cmake says why): regenerated when any
# of them changes; outputs that come out the same keep their time stamps, so only changed types recompile.
function(flexstereo_fastddsgen root tag)
  set(idls ${ARGN})
  set(outputs "")
  set(deps "")
  set(names "")
  foreach(idl ${idls})
    get_filename_component(dir ${idl} DIRECTORY)
    get_filename_component(name ${idl} NAME_WE)
    if(name IN_LIST names)
      message(FATAL_ERROR "two IDLs named ${name} under ${root}: fastddsgen's flat output would mix them")
    endif()
    list(APPEND names ${name})
    set(out ${FLEXSTEREO_GEN_DIR}/${dir})
    list(APPEND outputs ${out}/${name}.h ${out}/${name}.cxx ${out}/${name}PubSubTypes.h ${out}/${name}PubSubTypes.cxx)
    list(APPEND deps ${root}/${idl})
  endforeach()
  list(JOIN idls "|" idl_arg)
  list(LENGTH idls n)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -DFASTDDSGEN=${FASTDDSGEN} -DIDL_ROOT=${root} "-DIDLS=${idl_arg}"
            -DOUT_DIR=${FLEXSTEREO_GEN_DIR} -DSCRATCH=${CMAKE_CURRENT_BINARY_DIR}/scratch/${tag}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/fastddsgen_batch.cmake
    DEPENDS ${deps} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/fastddsgen_batch.cmake
    COMMENT "fastddsgen: ${n} IDLs of ${tag}"
    VERBATIM)
  set(gen_sources ${gen_sources} ${outputs} PARENT_SCOPE)
endfunction()

flexstereo_fastddsgen(${CMAKE_CURRENT_SOURCE_DIR} main ${idls})
if(humble_idls)
  flexstereo_fastddsgen(${humble_root} humble ${humble_idls})
endif()

configure_file(msg_dir.hpp.in ${FLEXSTEREO_GEN_DIR}/flexstereo_msgs/msg_dir.hpp @ONLY)

# Full ros2msg schema text of every type, compiled in (Foxglove / MCAP need no source tree at run time).
file(GLOB_RECURSE msg_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.msg)
set(schemas_cpp ${CMAKE_CURRENT_BINARY_DIR}/ros2msg_schemas.cpp)
add_custom_command(
  OUTPUT ${schemas_cpp}
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gen_schemas.py ${FLEXSTEREO_ROS_DISTRO_GID} ${schemas_cpp}
  DEPENDS ${msg_files} ${CMAKE_CURRENT_SOURCE_DIR}/gen_schemas.py ${CMAKE_CURRENT_SOURCE_DIR}/msg2idl.py
  COMMENT "Generating ros2msg schemas"
  VERBATIM)

add_library(flexstereo_msgs STATIC ${gen_sources} ${schemas_cpp})
# SYSTEM: generated code is not ours to warn about, in this library or in its consumers.
target_include_directories(flexstereo_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(flexstereo_msgs SYSTEM PUBLIC ${FLEXSTEREO_GEN_DIR})
target_compile_options(flexstereo_msgs PRIVATE -w)
target_link_libraries(flexstereo_msgs PUBLIC fastrtps fastcdr)

# cmake -P helper: runs fastddsgen on ONE rosidl-style IDL and keeps only that IDL's four files.
# fastddsgen also writes every included type flat into -d; those copies would shadow the real ones, so it
# runs in a scratch folder. Must run from the IDL root with -I <root> (an #include without it crashes 2.3).
# -t: fastddsgen writes the preprocessed IDL to <temp dir>/<IDL file name>.cc, /tmp by default, so two
# builds (any two build trees on the machine) generating the same IDL at once overwrote each other's
# input ("mismatched input '<EOF>'" in a CI run). The scratch folder is per build tree and IDL.
# Inputs: FASTDDSGEN, IDL_ROOT, IDL (relative to IDL_ROOT), OUT_DIR, SCRATCH.
get_filename_component(name_ ${IDL} NAME_WE)
file(REMOVE_RECURSE ${SCRATCH})
file(MAKE_DIRECTORY ${SCRATCH} ${OUT_DIR})
execute_process(
  COMMAND ${FASTDDSGEN} -replace -cs -I ${IDL_ROOT} -d ${SCRATCH} -t ${SCRATCH} ${IDL}
  WORKING_DIRECTORY ${IDL_ROOT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT EXISTS ${SCRATCH}/${name_}PubSubTypes.cxx)
  message(FATAL_ERROR "fastddsgen failed on ${IDL_ROOT}/${IDL} (exit ${rc}):\n${out}")
endif()
# fastddsgen 2.x's PubSubType::serialize/deserialize catch only NotEnoughMemoryException; a malformed
# sample off the network (bad encapsulation, sequence over its bound) throws BadParamException through
# Fast DDS's take(). Catch the base class: the sample is then rejected like a short one (tests/fuzz/fuzz_cdr).
file(READ ${SCRATCH}/${name_}PubSubTypes.cxx pubsub_)
string(REPLACE "catch (eprosima::fastcdr::exception::NotEnoughMemoryException& /*exception*/)"
               "catch (eprosima::fastcdr::exception::Exception& /*exception*/)" pubsub_ "${pubsub_}")
file(WRITE ${SCRATCH}/${name_}PubSubTypes.cxx "${pubsub_}")
foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx)
  file(COPY_FILE ${SCRATCH}/${name_}${suffix} ${OUT_DIR}/${name_}${suffix} ONLY_IF_DIFFERENT)
endforeach()
file(REMOVE_RECURSE ${SCRATCH})

# cmake -P helper: runs fastddsgen ONCE over every rosidl-style IDL of one root and files each IDL's four
# outputs under OUT_DIR/<pkg>/msg/dds_/. One JVM for all IDLs: started per IDL, fastddsgen took 6-25 s
# each (most of it JVM start and class loading), minutes per build tree; batched, about a minute.
# fastddsgen writes flat into -d (every output named after its IDL's base name, which idl/CMakeLists.txt
# checks is unique), so it runs in a scratch folder and only each IDL's own files are kept.
# Must run from the IDL root with -I <root> (an #include without it crashes 2.3).
# -t: fastddsgen writes the preprocessed IDL to <temp dir>/<IDL file name>.cc, /tmp by default, so two
# build trees generating at once would overwrite each other's input; the scratch folder is per tree.
# Inputs: FASTDDSGEN, IDL_ROOT, IDLS ('|'-separated, relative to IDL_ROOT), OUT_DIR, SCRATCH.
string(REPLACE "|" ";" idls_ "${IDLS}")
file(REMOVE_RECURSE ${SCRATCH})
file(MAKE_DIRECTORY ${SCRATCH})
execute_process(
  COMMAND ${FASTDDSGEN} -replace -cs -I ${IDL_ROOT} -d ${SCRATCH} -t ${SCRATCH} ${idls_}
  WORKING_DIRECTORY ${IDL_ROOT}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fastddsgen failed on the IDLs of ${IDL_ROOT} (exit ${rc}):\n${out}")
endif()
foreach(idl_ ${idls_})
  get_filename_component(name_ ${idl_} NAME_WE)
  get_filename_component(dir_ ${idl_} DIRECTORY)
  foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx)
    set(file_ ${SCRATCH}/${name_}${suffix})
    if(NOT EXISTS ${file_})
      message(FATAL_ERROR "fastddsgen wrote no ${name_}${suffix} for ${IDL_ROOT}/${idl_}:\n${out}")
    endif()
    file(READ ${file_} text_)
    # Comments naming Java objects ("StructTypeCode@433defed") change on every run: without them the
    # output is a function of the IDL alone, so ccache hits across build trees and clean clones.
    string(REGEX REPLACE "(typecode\\.[A-Za-z]+)@[0-9a-f]+" "\\1" text_ "${text_}")
    # fastddsgen 2.x's PubSubType::serialize/deserialize catch only NotEnoughMemoryException; a malformed
    # sample off the network (bad encapsulation, sequence over its bound) throws BadParamException through
    # Fast DDS's take(). Catch the base class: the sample is then rejected like a short one (fuzz_cdr).
    string(REPLACE "catch (eprosima::fastcdr::exception::NotEnoughMemoryException& /*exception*/)"
                   "catch (eprosima::fastcdr::exception::Exception& /*exception*/)" text_ "${text_}")
    file(WRITE ${file_} "${text_}")
    file(MAKE_DIRECTORY ${OUT_DIR}/${dir_})
    file(COPY_FILE ${file_} ${OUT_DIR}/${dir_}/${name_}${suffix} ONLY_IF_DIFFERENT)
  endforeach()
endforeach()
file(REMOVE_RECURSE ${SCRATCH})

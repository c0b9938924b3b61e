# Stage libraries (no DDS inside) first, then the runtime, then each stage's DDS adapters
# (<stage>/component) and the CLI that links them all.
set(FLEXSTEREO_STAGES sim vision filter calib depth eval record bridge monitor sync)
add_subdirectory(common)
add_subdirectory(imageio)
add_subdirectory(dataset)
foreach(stage ${FLEXSTEREO_STAGES})
  add_subdirectory(${stage})
endforeach()
add_subdirectory(core)
foreach(stage ${FLEXSTEREO_STAGES})
  add_subdirectory(${stage}/component ${CMAKE_CURRENT_BINARY_DIR}/${stage}_component)
endforeach()
add_subdirectory(cli)

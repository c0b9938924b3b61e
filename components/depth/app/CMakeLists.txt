# flexstereo_depth_app: the `flexstereo depth-middlebury` and `flexstereo realdata` front ends (CLI11)
# over flexstereo_depth; the stage library itself has no command-line dependency.
flexstereo_add_library(flexstereo_depth_app SOURCES cli.cpp realdata_cli.cpp DEPS flexstereo_depth CLI11::CLI11)
target_compile_definitions(flexstereo_depth_app PRIVATE FLEXSTEREO_DEFAULT_SHARED_DIR="${FLEXSTEREO_SHARED_DIR}")

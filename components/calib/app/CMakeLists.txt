# flexstereo_calib_app: the `flexstereo calib` front end (CLI11) over flexstereo_calib; the stage library itself
# has no command-line dependency.
flexstereo_add_library(flexstereo_calib_app SOURCES cli.cpp DEPS flexstereo_calib CLI11::CLI11)

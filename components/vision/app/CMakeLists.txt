# flexstereo_vision_app: the `flexstereo vision` front end (CLI11) over flexstereo_vision; the stage library itself
# has no command-line dependency.
flexstereo_add_library(flexstereo_vision_app SOURCES cli.cpp DEPS flexstereo_vision CLI11::CLI11)

# flexstereo_sim_app: the `flexstereo sim` front end (CLI11) over flexstereo_sim; the stage library itself
# has no command-line dependency.
flexstereo_add_library(flexstereo_sim_app SOURCES cli.cpp DEPS flexstereo_sim CLI11::CLI11)

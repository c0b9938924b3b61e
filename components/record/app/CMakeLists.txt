# flexstereo_record_app: the `flexstereo mcap ...` front end (CLI11) over flexstereo_record; the stage library itself
# has no command-line dependency.
flexstereo_add_library(flexstereo_record_app SOURCES cli.cpp DEPS flexstereo_record CLI11::CLI11)

# flexstereo_record: MCAP writer/reader (profile ros2, cdr + ros2msg), no DDS inside. docs/record.md
flexstereo_add_library(flexstereo_record
  SOURCES src/format.cpp src/writer.cpp src/reader.cpp src/ros2.cpp src/player.cpp
  DEPS flexstereo_msgs yaml-cpp zstd lz4 z)
add_subdirectory(app)

# Humble layout: char[24] (ROS 2 char = uint8).
char[24] data

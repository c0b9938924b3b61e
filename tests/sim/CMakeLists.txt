# tests/CMakeLists.txt has no 'dataset' entry: the dataset tests are added from here.
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../dataset ${CMAKE_CURRENT_BINARY_DIR}/../dataset)

# Header-only helpers shared by test folders. node_package.hpp: run Node.js reference clients.
add_library(flexstereo_test_node INTERFACE)
target_include_directories(flexstereo_test_node INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

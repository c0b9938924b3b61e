# Added from tests/sim/CMakeLists.txt (tests/CMakeLists.txt has no 'dataset' entry).
flexstereo_add_gtest(test_dataset SOURCES test_dataset.cpp DEPS flexstereo_dataset opencv_imgproc TIMEOUT 60 LABELS dataset)

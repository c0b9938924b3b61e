# Image I/O: round trips, the shared data's real files against what OpenCV's imgcodecs gave, and
# corrupt input. zlib builds the PNG variants (palette, alpha, 1-bit) byte by byte as the reference.
find_package(ZLIB REQUIRED)
flexstereo_add_gtest(test_imageio SOURCES test_imageio.cpp DEPS flexstereo_imageio opencv_imgproc ZLIB::ZLIB
  TIMEOUT 60 LABELS imageio)

# flexstereo_imageio: PNG, JPEG, PNM and float TIFF in and out of cv::Mat on libpng, TurboJPEG and
# libtiff, so nothing links OpenCV's imgcodecs (Debian's pulls in GDAL, poppler, HDF5, ...: 150 MB of
# shared libraries in the runtime image).
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TurboJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
flexstereo_add_library(flexstereo_imageio
  SOURCES src/image_io.cpp src/png.cpp src/jpeg.cpp src/tiff.cpp
  DEPS opencv_core)
target_link_libraries(flexstereo_imageio PRIVATE opencv_imgproc PNG::PNG TIFF::TIFF PkgConfig::TurboJPEG)

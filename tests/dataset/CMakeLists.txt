# tests/CMakeLists.txt has no 'dataset' entry yet, so tests/sim adds this folder; the guard keeps a
# later direct add_subdirectory(dataset) from defining the target twice.
if(TARGET test_dataset)
  return()
endif()
flexstereo_add_gtest(test_dataset SOURCES test_dataset.cpp test_real_stereo.cpp DEPS flexstereo_dataset opencv_imgproc opencv_calib3d opencv_imgcodecs flexstereo_imageio
  TIMEOUT 60 LABELS dataset)

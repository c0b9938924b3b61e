# flexstereo_sync: pairing of two cameras' frames by stamp and conversion of driver encodings to the
# mono8 of a StereoImagePair (OpenCV, no DDS). docs/sync.md
flexstereo_add_library(flexstereo_sync
  SOURCES src/pairing.cpp src/encoding.cpp
  DEPS flexstereo_common opencv_core opencv_imgproc)

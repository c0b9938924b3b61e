flexstereo_add_gtest(test_calib SOURCES test_wing_model.cpp test_kalibr.cpp DEPS flexstereo_calib_app TIMEOUT 60 LABELS calib)
flexstereo_add_gtest(test_rig_shapes SOURCES test_rig_shapes.cpp DEPS flexstereo_calib flexstereo_filter TIMEOUT 60
  LABELS calib)
flexstereo_add_gtest(test_wing_terms SOURCES test_wing_terms.cpp DEPS flexstereo_calib flexstereo_core flexstereo_filter
  TIMEOUT 60 LABELS calib)

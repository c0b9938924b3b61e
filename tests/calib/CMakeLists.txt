flexstereo_add_gtest(test_calib SOURCES test_wing_model.cpp test_kalibr.cpp DEPS flexstereo_calib TIMEOUT 60 LABELS calib)

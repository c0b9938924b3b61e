flexstereo_add_gtest(test_eval SOURCES test_metrics.cpp test_evaluate.cpp test_summary.cpp DEPS flexstereo_eval TIMEOUT 120 LABELS eval)
# Simulates a tiny flight through every stage library: slower, separate binary.
flexstereo_add_gtest(test_eval_runner SOURCES test_runner.cpp DEPS flexstereo_eval TIMEOUT 300 LABELS eval)
# The recording of the path that flies (MCAP of DDS samples): needs the message types.
flexstereo_add_gtest(test_flown_recording SOURCES test_flown_recording.cpp DEPS flexstereo_eval_components
                     TIMEOUT 60 LABELS eval)

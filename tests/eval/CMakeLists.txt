flexstereo_add_gtest(test_eval SOURCES test_metrics.cpp test_evaluate.cpp DEPS flexstereo_eval TIMEOUT 120 LABELS eval)
# Simulates a tiny flight through every stage library: slower, separate binary.
flexstereo_add_gtest(test_eval_runner SOURCES test_runner.cpp DEPS flexstereo_eval TIMEOUT 300 LABELS eval)

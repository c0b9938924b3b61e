flexstereo_add_gtest(test_eval SOURCES test_metrics.cpp test_evaluate.cpp DEPS flexstereo_eval TIMEOUT 120 LABELS eval)
# Simulates a tiny flight through every stage library: slower, separate binary.
flexstereo_add_gtest(test_eval_runner SOURCES test_runner.cpp DEPS flexstereo_eval TIMEOUT 300 LABELS eval slow)
# Stand-alone driver of `eval` and `depth-middlebury` until the `flexstereo` executable links them.
add_executable(eval_tool eval_tool.cpp)
target_link_libraries(eval_tool PRIVATE flexstereo_eval flexstereo_depth)

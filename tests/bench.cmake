# urcam bench and the solve-quality regression (docs/benchmarks.md).

# Comparison rules of the baseline, JSON round trip, metrics of a real plan (library).
urcam_add_gtest(bench_test SOURCES bench_cli_test.cpp LIBS urcam::solvers urcam::robots urcam::core)
target_compile_definitions(bench_test PRIVATE URCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The regression itself: the fixed quick jobs against tests/regression/baseline.json; prints the
# differences and fails (exit 4) on a regression. Timing is not compared. About 20 s.
add_test(NAME bench_regression
  COMMAND urcam bench --quick --examples ${PROJECT_SOURCE_DIR}/examples
    --baseline ${CMAKE_CURRENT_SOURCE_DIR}/regression/baseline.json)
set_tests_properties(bench_regression PROPERTIES LABELS bench_regression TIMEOUT 120)

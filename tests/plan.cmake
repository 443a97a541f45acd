# `urcam plan` end to end: examples, broken jobs, determinism, interrupted runs.
find_package(nlohmann_json 3 REQUIRED)
urcam_add_gtest(plan_cli_test SOURCES plan_cli_test.cpp LIBS urcam::robots urcam::core
  nlohmann_json::nlohmann_json urcam_opencv::imgcodecs urcam_opencv::core)
add_dependencies(plan_cli_test urcam)
target_compile_definitions(plan_cli_test PRIVATE URCAM_CLI_EXE="$<TARGET_FILE:urcam>"
  URCAM_ROBOTS_DATA_DIR="${PROJECT_SOURCE_DIR}/robots/data"
  URCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

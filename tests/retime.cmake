# Retiming of a fixed joint path (urcam::core retime): the shared TOPP-RA anchor path (skipped when
# ../shared/data/retime is absent), analytic single-joint cases, 1 kHz limit checks, bad inputs.
urcam_add_gtest(retime_test SOURCES retime_test.cpp LIBS urcam::core)

# `urcam retime` run as a child process: output CSV, summary, exit codes and messages.
urcam_add_gtest(retime_cli_test SOURCES retime_cli_test.cpp LIBS urcam::core)
add_dependencies(retime_cli_test urcam)
target_compile_definitions(retime_cli_test PRIVATE URCAM_CLI_EXE="$<TARGET_FILE:urcam>"
  URCAM_ROBOTS_DATA_DIR="${PROJECT_SOURCE_DIR}/robots/data")

# Jerk-limited retiming through Ipopt (urcam::solvers retime_with_jerk): FD-checked derivatives,
# the anchor path's jerk at 1 kHz.
urcam_add_gtest(retime_jerk_test SOURCES retime_jerk_test.cpp LIBS urcam::solvers)

# The smooth path-speed profile (urcam::SpeedSpline) and its clock (retime_with_speed_spline)
# against closed forms: quadratics from their blossoms, constant speed, b = k s (1 - s).
urcam_add_gtest(speed_spline_test SOURCES speed_spline_test.cpp LIBS urcam::core)

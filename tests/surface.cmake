# Surface paths and poses (urcam/core/surface_path.hpp, path_poses.hpp) with the closest-point
# index (urcam/solvers/mesh_query.hpp), and `urcam surface` run as a child process.
urcam_add_gtest(surface_test SOURCES surface_test.cpp LIBS urcam::core urcam::solvers)

urcam_add_gtest(surface_cli_test SOURCES surface_cli_test.cpp LIBS urcam::core)
add_dependencies(surface_cli_test urcam)
target_compile_definitions(surface_cli_test PRIVATE URCAM_CLI_EXE="$<TARGET_FILE:urcam>")

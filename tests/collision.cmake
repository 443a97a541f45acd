# Collision model (urcam/solvers/collision.hpp): analytic distances, gradients against finite
# differences, the UR5 meshes, self-collision, tip allowance, the segment (tunnelling) check.
# FCL itself is the oracle of the mesh–primitive fast path (its own traversal and GJK).
find_package(fcl REQUIRED)
urcam_add_gtest(collision_test SOURCES collision_test.cpp
  LIBS urcam::solvers urcam::robots urcam::core fcl)

find_package(nlohmann_json 3 REQUIRED)
# `urcam collide` run as a child process: reports, exit codes, bad input, determinism.
urcam_add_gtest(collision_cli_test SOURCES collision_cli_test.cpp
  LIBS urcam::robots urcam::core nlohmann_json::nlohmann_json)
add_dependencies(collision_cli_test urcam)
target_compile_definitions(collision_cli_test PRIVATE URCAM_CLI_EXE="$<TARGET_FILE:urcam>"
  URCAM_ROBOTS_DATA_DIR="${PROJECT_SOURCE_DIR}/robots/data")
# Issue 7's scenarios through solve_path: a seam along a wall (free Z used / first collision
# reported), a fillet weld round a tube on a plate (../shared), self-collision.
urcam_add_gtest(collision_scenarios_test SOURCES collision_scenarios_test.cpp
  LIBS urcam::solvers urcam::robots urcam::core)

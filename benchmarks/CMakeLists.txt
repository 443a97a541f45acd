# Google Benchmark programs. Run: build/benchmarks/bench_kinematics --benchmark_repetitions=10
# --benchmark_report_aggregates_only=true (medians are what the notes report).
find_package(benchmark REQUIRED)

add_executable(bench_kinematics bench_kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE urcam::robots benchmark::benchmark)
urcam_set_warnings(bench_kinematics)

# 1 MP drawing through the whole image path pipeline (urcam::core image_path). Run:
# build/benchmarks/bench_image --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
add_executable(bench_image bench_image.cpp)
target_link_libraries(bench_image PRIVATE urcam::core urcam_opencv::imgcodecs
  urcam_opencv::imgproc urcam_opencv::core benchmark::benchmark)
urcam_set_warnings(bench_image)

# Retiming of the shared TOPP-RA anchor path (urcam::core retime). Run:
# build/benchmarks/bench_retime --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
add_executable(bench_retime bench_retime.cpp)
get_filename_component(URCAM_BENCH_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
target_compile_definitions(bench_retime PRIVATE URCAM_SHARED_DATA_DIR="${URCAM_BENCH_SHARED_DATA_DIR}")
target_link_libraries(bench_retime PRIVATE urcam::core benchmark::benchmark)
urcam_set_warnings(bench_retime)

# 1 000 000-triangle binary STL through load + weld + clean-up + orientation + normals
# (urcam::core mesh). Run: build/benchmarks/bench_mesh --benchmark_repetitions=5
# --benchmark_report_aggregates_only=true
add_executable(bench_mesh bench_mesh.cpp)
target_link_libraries(bench_mesh PRIVATE urcam::core urcam::solvers benchmark::benchmark)
urcam_set_warnings(bench_mesh)

# Stage 1 of the joint-path solver (urcam::core choose_branches) on a drawing in front of a UR5,
# N = 455 / 2400 / 10000, free-Z 0 and pi (8 samples). Run: build/benchmarks/bench_branch_choice
# --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(bench_branch_choice bench_branch_choice.cpp)
target_link_libraries(bench_branch_choice PRIVATE urcam::robots benchmark::benchmark)
urcam_set_warnings(bench_branch_choice)

# Surface paths on a 100 000-triangle wavy plate (geodesic, plane, poses), closest-point queries
# and the 1 000 000-triangle topology and FCL index builds (urcam::core surface_path,
# urcam::solvers mesh_query). Run: build/benchmarks/bench_surface --benchmark_repetitions=5
# --benchmark_report_aggregates_only=true
add_executable(bench_surface bench_surface.cpp)
target_link_libraries(bench_surface PRIVATE urcam::core urcam::solvers benchmark::benchmark)
urcam_set_warnings(bench_surface)

# Collision queries (urcam::solvers collision): whole UR5 cell, tool vs a 100 000-triangle part,
# the solver hook, the segment check; OBBRSS / RSS / kIOS. Run: build/benchmarks/bench_collision
# --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(bench_collision bench_collision.cpp)
target_compile_definitions(bench_collision PRIVATE URCAM_SHARED_DATA_DIR="${URCAM_BENCH_SHARED_DATA_DIR}")
target_link_libraries(bench_collision PRIVATE urcam::solvers urcam::robots benchmark::benchmark)
urcam_set_warnings(bench_collision)

# Stage 1 + stage 2 of the joint-path solver (urcam::solvers solve_path), N = 100 / 1000 exact
# Hessian, N = 100 L-BFGS. Run: build/benchmarks/bench_path_nlp --benchmark_repetitions=5
# --benchmark_report_aggregates_only=true
add_executable(bench_path_nlp bench_path_nlp.cpp)
target_link_libraries(bench_path_nlp PRIVATE urcam::solvers urcam::robots benchmark::benchmark)
urcam_set_warnings(bench_path_nlp)

# Numeric IK (urcam::core numeric_ik) on 10 000 random reachable UR5 poses from random seeds:
# success rate and median per solve. Run: build/benchmarks/bench_numeric_ik
# --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
add_executable(bench_numeric_ik bench_numeric_ik.cpp)
target_link_libraries(bench_numeric_ik PRIVATE urcam::robots benchmark::benchmark)
urcam_set_warnings(bench_numeric_ik)

# Jerk-limited retiming of the shared TOPP-RA anchor path through Ipopt (urcam::solvers
# retime_with_jerk), N = 100 / 1000 / 2400 / 10000, jmax 100 rad/s^3. Run:
# build/benchmarks/bench_retime_jerk --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(bench_retime_jerk bench_retime_jerk.cpp)
target_compile_definitions(bench_retime_jerk PRIVATE URCAM_SHARED_DATA_DIR="${URCAM_BENCH_SHARED_DATA_DIR}")
target_link_libraries(bench_retime_jerk PRIVATE urcam::solvers benchmark::benchmark)
urcam_set_warnings(bench_retime_jerk)

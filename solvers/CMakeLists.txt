# urcam::solvers — back-end neutral nonlinear-program interface with Ipopt and NLopt adapters.
# Neither Ipopt nor NLopt appears in the public headers, so both are private dependencies (the
# package config re-finds them for static-library consumers).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)
# FCL 0.7 (libfcl-dev) for collision and closest-point queries; its templated types stay out of
# the public headers.
find_package(fcl REQUIRED)
# qhull (libqhull-dev, reentrant C API libqhull_r): convex hulls of the robot link meshes.
pkg_check_modules(QHULL REQUIRED IMPORTED_TARGET qhull_r)
# nlohmann-json (header only) writes the plan report.
find_package(nlohmann_json 3 REQUIRED)

add_library(urcam_solvers
  src/nonlinear_program.cpp
  src/solve.cpp
  src/problem_setup.cpp
  src/derivative_check.cpp
  src/ipopt_solver.cpp
  src/retime_jerk.cpp
  src/retime_jerk_problem.cpp
  src/nlopt_solver.cpp
  src/plan.cpp
  src/bench.cpp
  src/collision_scene.cpp
  src/collision_query.cpp
  src/mesh_query.cpp
  src/path_problem.cpp
  src/path_solve.cpp
  src/coupled_timing.cpp
)
add_library(urcam::solvers ALIAS urcam_solvers)
set_target_properties(urcam_solvers PROPERTIES EXPORT_NAME solvers OUTPUT_NAME urcam_solvers
  POSITION_INDEPENDENT_CODE ON)
target_compile_features(urcam_solvers PUBLIC cxx_std_20)
target_include_directories(urcam_solvers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(urcam_solvers PUBLIC Eigen3::Eigen urcam::core PRIVATE PkgConfig::IPOPT NLopt::nlopt fcl
  PkgConfig::QHULL nlohmann_json::nlohmann_json)
urcam_set_warnings(urcam_solvers)

install(TARGETS urcam_solvers EXPORT urcamTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

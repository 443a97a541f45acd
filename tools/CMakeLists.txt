# urcam executable: a thin command line over urcam::core and urcam::robots.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Value/unit parsing and formatting, shared by the subcommands and unit-tested by tests/cli_test.
add_library(urcam_cli_parse STATIC cli_parse.cpp)
target_include_directories(urcam_cli_parse PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(urcam_cli_parse PUBLIC urcam::core)
urcam_set_warnings(urcam_cli_parse)

add_executable(urcam main.cpp commands.cpp cli_robot.cpp)
target_sources(urcam PRIVATE cmd_image.cpp)
target_sources(urcam PRIVATE cmd_script.cpp)
target_sources(urcam PRIVATE cmd_check.cpp)
target_sources(urcam PRIVATE cmd_retime.cpp)
target_sources(urcam PRIVATE cmd_mesh.cpp)
target_sources(urcam PRIVATE cmd_surface.cpp)
target_sources(urcam PRIVATE cmd_solve.cpp)
target_sources(urcam PRIVATE cmd_plan.cpp cli_job.cpp)
target_sources(urcam PRIVATE cmd_collide.cpp cli_collision.cpp)
target_sources(urcam PRIVATE cmd_view.cpp)
target_sources(urcam PRIVATE cmd_bench.cpp)
include(${PROJECT_SOURCE_DIR}/tools/web/picker.cmake)  # urcam pick: cmd_pick.cpp + cpp-httplib
target_link_libraries(urcam PRIVATE urcam_cli_parse urcam::core urcam::robots urcam::solvers CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(urcam PRIVATE URCAM_VERSION="${PROJECT_VERSION}")
# Installed next to lib/ (relevant only when urcam is built with shared libraries).
set_target_properties(urcam PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
urcam_set_warnings(urcam)

install(TARGETS urcam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

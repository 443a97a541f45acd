find_package(GTest REQUIRED)
include(GoogleTest)

# Folder with the third-party test data (../shared/data beside the checkout). Tests that need it
# skip with a message when it is absent.
get_filename_component(URCAM_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

# urcam_add_gtest(NAME SOURCES a.cpp b.cpp LIBS x y)
function(urcam_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    URCAM_SHARED_DATA_DIR="${URCAM_SHARED_DATA_DIR}"
    URCAM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  urcam_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

include(core.cmake OPTIONAL)
include(robots.cmake OPTIONAL)
include(solvers.cmake OPTIONAL)
include(cli.cmake OPTIONAL)
include(install.cmake OPTIONAL)
include(urscript.cmake OPTIONAL)
include(image.cmake OPTIONAL)
include(mesh.cmake OPTIONAL)
include(retime.cmake OPTIONAL)
include(branch_choice.cmake OPTIONAL)
include(surface.cmake OPTIONAL)
include(collision.cmake OPTIONAL)
include(path_nlp.cmake OPTIONAL)
include(viewer.cmake OPTIONAL)
include(bench.cmake OPTIONAL)
include(plan.cmake OPTIONAL)
include(coupled.cmake OPTIONAL)

# Tests of the urcam command line: the value/unit parser, and the built executable run as a child
# process (its absolute path is compiled in, so the tests do not depend on the working directory).
find_package(nlohmann_json 3 REQUIRED)
urcam_add_gtest(cli_test SOURCES cli_test.cpp LIBS urcam_cli_parse urcam::core
  nlohmann_json::nlohmann_json)
add_dependencies(cli_test urcam)
target_compile_definitions(cli_test PRIVATE
  URCAM_CLI_EXE="$<TARGET_FILE:urcam>"
  URCAM_ROBOTS_DATA_DIR="${PROJECT_SOURCE_DIR}/robots/data"
  URCAM_PROJECT_VERSION="${PROJECT_VERSION}")
# docs/cli.md is generated from the built program's --help (scripts/generate-cli-reference.sh):
# this test fails when the two differ, so the reference cannot drift.
add_test(NAME cli_reference_is_current
  COMMAND bash -c "diff -u \"$1\" <(\"$2\" \"$3\")" _ ${PROJECT_SOURCE_DIR}/docs/cli.md
    ${PROJECT_SOURCE_DIR}/scripts/generate-cli-reference.sh $<TARGET_FILE:urcam>)

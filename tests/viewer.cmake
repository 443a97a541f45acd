# The HTML report (urcam view): its data against forward kinematics (GoogleTest), and the page in
# a real browser; the surface picker (urcam pick) in a real browser against its local server
# (Debian's chromium driven by playwright-core from tools/web/node_modules).
find_package(nlohmann_json 3 REQUIRED)
urcam_add_gtest(viewer_test SOURCES viewer_test.cpp
  LIBS urcam::core urcam::robots nlohmann_json::nlohmann_json)

# Skipped (exit 77) with a message when chromium, node or tools/web/node_modules is missing.
find_program(URCAM_NODE node)
if(URCAM_NODE)
  add_test(NAME viewer_browser
    COMMAND ${URCAM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_browser_test.mjs
      --urcam $<TARGET_FILE:urcam> --web ${PROJECT_SOURCE_DIR}/tools/web
      --out ${CMAKE_CURRENT_BINARY_DIR}/viewer_browser)
  # The picker serves on 127.0.0.1 only (an ephemeral port) and stops on its own "Quit".
  add_test(NAME picker_browser
    COMMAND ${URCAM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/picker_browser_test.mjs
      --urcam $<TARGET_FILE:urcam> --web ${PROJECT_SOURCE_DIR}/tools/web
      --out ${CMAKE_CURRENT_BINARY_DIR}/picker_browser)
else()
  foreach(name viewer_browser picker_browser)
    add_test(NAME ${name}
      COMMAND sh -c "echo 'SKIPPED: node not found (run scripts/install-deps.sh)'; exit 77")
  endforeach()
endif()
set_tests_properties(viewer_browser picker_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
  LABELS viewer)

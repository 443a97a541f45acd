# The pages of the HTML report (src/report.html + src/viewer.js) and of the surface picker
# (src/picker.html + src/picker.js), their JavaScript with three.js bundled by
# esbuild from tools/web/node_modules (the versions pinned in tools/web/package-lock.json), are
# compiled into urcam::core as strings, so `urcam view` writes one self-contained page and looks
# nothing up at run time. Included from core/CMakeLists.txt after urcam_core is defined. No
# network: node_modules comes from `npm ci` in scripts/install-deps.sh. Without it the build
# still succeeds and `urcam view` says what to run.
set(URCAM_WEB_DIR ${PROJECT_SOURCE_DIR}/tools/web)
set(_urcam_web_out ${CMAKE_CURRENT_BINARY_DIR}/generated/html_report_assets.cpp)
set(_urcam_web_bundle ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer.bundle.js)
find_program(URCAM_ESBUILD esbuild PATHS ${URCAM_WEB_DIR}/node_modules/.bin NO_DEFAULT_PATH
  NO_CACHE)
# Re-run CMake when `npm ci` (re)populates node_modules.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${URCAM_WEB_DIR}/package-lock.json)
if(EXISTS ${URCAM_WEB_DIR}/node_modules/.package-lock.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
    ${URCAM_WEB_DIR}/node_modules/.package-lock.json)
endif()
if(URCAM_ESBUILD AND EXISTS ${URCAM_WEB_DIR}/node_modules/three/package.json)
  set(URCAM_VIEWER_ASSETS ON)
  file(GLOB _urcam_web_sources CONFIGURE_DEPENDS ${URCAM_WEB_DIR}/src/*.js)
  add_custom_command(OUTPUT ${_urcam_web_bundle}
    COMMAND ${URCAM_ESBUILD} ${URCAM_WEB_DIR}/src/viewer.js --bundle --minify --format=iife
      --target=es2020 --charset=ascii --legal-comments=eof --log-level=warning
      --outfile=${_urcam_web_bundle}
    WORKING_DIRECTORY ${URCAM_WEB_DIR}
    DEPENDS ${_urcam_web_sources} ${URCAM_WEB_DIR}/package-lock.json
    COMMENT "Bundling the HTML report's JavaScript (three.js) with esbuild"
    VERBATIM)
  set(_urcam_web_picker ${CMAKE_CURRENT_BINARY_DIR}/generated/picker.bundle.js)
  add_custom_command(OUTPUT ${_urcam_web_picker}
    COMMAND ${URCAM_ESBUILD} ${URCAM_WEB_DIR}/src/picker.js --bundle --minify --format=iife
      --target=es2020 --charset=ascii --legal-comments=eof --log-level=warning
      --outfile=${_urcam_web_picker}
    WORKING_DIRECTORY ${URCAM_WEB_DIR}
    DEPENDS ${_urcam_web_sources} ${URCAM_WEB_DIR}/package-lock.json
    COMMENT "Bundling the surface picker's JavaScript (three.js) with esbuild"
    VERBATIM)
  add_custom_command(OUTPUT ${_urcam_web_out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${_urcam_web_out} -DTEMPLATE=${URCAM_WEB_DIR}/src/report.html
      -DBUNDLE=${_urcam_web_bundle} -DPICKER_TEMPLATE=${URCAM_WEB_DIR}/src/picker.html
      -DPICKER_BUNDLE=${_urcam_web_picker} -P ${URCAM_WEB_DIR}/embed_assets.cmake
    DEPENDS ${_urcam_web_bundle} ${_urcam_web_picker} ${URCAM_WEB_DIR}/src/report.html
      ${URCAM_WEB_DIR}/src/picker.html ${URCAM_WEB_DIR}/embed_assets.cmake
    COMMENT "Embedding the HTML report page"
    VERBATIM)
else()
  set(URCAM_VIEWER_ASSETS OFF)
  message(WARNING "urcam view: tools/web/node_modules is missing (no esbuild or three.js), so the "
    "HTML report is built without its page; `urcam view` will fail with a message. Run "
    "scripts/install-deps.sh (it runs `npm ci` in tools/web) and re-run CMake.")
  add_custom_command(OUTPUT ${_urcam_web_out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${_urcam_web_out} -P ${URCAM_WEB_DIR}/embed_assets.cmake
    DEPENDS ${URCAM_WEB_DIR}/embed_assets.cmake
    COMMENT "Embedding an empty HTML report page (tools/web/node_modules missing)"
    VERBATIM)
endif()
target_sources(urcam_core PRIVATE ${_urcam_web_out})
# three.js is MIT-licensed and its code is inside every report.html: ship the notice.
install(FILES ${URCAM_WEB_DIR}/LICENSE-three.txt DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/urcam)

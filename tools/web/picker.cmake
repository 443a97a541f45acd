# `urcam pick` serves its page with cpp-httplib (Debian libcpp-httplib-dev, found by pkg-config).
# Included from tools/CMakeLists.txt after the urcam target. Without it the command is compiled
# in but says what to install.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(URCAM_HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
target_sources(urcam PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cmd_pick.cpp)
if(URCAM_HTTPLIB_FOUND)
  target_link_libraries(urcam PRIVATE PkgConfig::URCAM_HTTPLIB)
  target_compile_definitions(urcam PRIVATE URCAM_HAVE_HTTPLIB=1)
else()
  target_compile_definitions(urcam PRIVATE URCAM_HAVE_HTTPLIB=0)
  message(WARNING "urcam pick: cpp-httplib not found (apt-get install libcpp-httplib-dev, or run "
    "scripts/install-deps.sh); the command will say so when run")
endif()

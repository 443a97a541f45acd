# urcam::core — pure geometry and kinematics; depends on Eigen only (no solver, FCL or urdfdom),
# plus OpenCV (core, imgproc, imgcodecs) PRIVATELY for the image path source: no OpenCV type is
# in a public header.
add_library(urcam_core
  src/pose.cpp
  src/kinematic_chain.cpp
  src/ur_kinematics.cpp
  src/ur_geometry_fit.cpp
  src/robot_model.cpp src/numeric_ik.cpp
  src/urscript_writer.cpp
  src/urscript_functions.cpp
  src/urscript_lexer.cpp
  src/urscript_parser.cpp
  src/urscript_eval.cpp
  src/urscript_check.cpp
  src/urscript_check_motion.cpp
  src/trajectory.cpp
  src/trajectory_csv.cpp
  src/file_io.cpp
  src/image_path.cpp
  src/image_path_skeleton.cpp
  src/retime.cpp
  src/retime_spline.cpp
  src/retime_speed_spline.cpp
  src/mesh_stl.cpp
  src/mesh_build.cpp
  src/surface_topology.cpp src/surface_geodesic.cpp src/surface_plane.cpp src/surface_path.cpp src/surface_seam.cpp src/path_poses.cpp
  src/branch_choice.cpp
  src/units.cpp
  src/job_file.cpp
  src/html_report.cpp
)
add_library(urcam::core ALIAS urcam_core)
include(${PROJECT_SOURCE_DIR}/tools/web/viewer_assets.cmake)  # HTML report page (urcam view)
# The URScript function list of the script checker (core/data/urscript_functions.tsv, made by
# scripts/convert-urscript-functions.sh) is compiled in, so no data file is looked up at run time.
set(URCAM_CORE_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/urscript_functions.tsv)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/urscript_functions.tsv
  URCAM_URSCRIPT_FUNCTIONS_TSV)
configure_file(src/urscript_functions_data.cpp.in generated/urscript_functions_data.cpp @ONLY)
target_sources(urcam_core PRIVATE
  ${CMAKE_CURRENT_BINARY_DIR}/generated/urscript_functions_data.cpp)
# The table is MIT-licensed third-party data: its licence ships with every install.
install(FILES data/LICENSE-urscript-functions.md DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/urcam)
set_target_properties(urcam_core PROPERTIES EXPORT_NAME core OUTPUT_NAME urcam_core
  POSITION_INDEPENDENT_CODE ON)
target_compile_features(urcam_core PUBLIC cxx_std_20)
target_include_directories(urcam_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(urcam_core PUBLIC Eigen3::Eigen Threads::Threads)

# OpenCV for the image path source. Debian's lean packages (libopencv-imgproc-dev,
# libopencv-imgcodecs-dev) ship no OpenCVConfig.cmake, so the libraries are found directly; the
# imported targets are GLOBAL so that the tests can draw synthetic images with them, and
# urcamConfig.cmake defines the same names for consumers of the static library.
find_path(URCAM_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(module core imgproc imgcodecs)
  find_library(URCAM_OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  add_library(urcam_opencv::${module} UNKNOWN IMPORTED GLOBAL)
  set_target_properties(urcam_opencv::${module} PROPERTIES
    IMPORTED_LOCATION "${URCAM_OPENCV_${module}_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${URCAM_OPENCV_INCLUDE_DIR}")
endforeach()
target_link_libraries(urcam_core PRIVATE
  urcam_opencv::imgcodecs urcam_opencv::imgproc urcam_opencv::core)
# yaml-cpp reads job files (job_file.cpp); no yaml-cpp type is in a public header.
find_package(yaml-cpp REQUIRED)
target_link_libraries(urcam_core PRIVATE yaml-cpp)
urcam_set_warnings(urcam_core)

install(TARGETS urcam_core EXPORT urcamTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

cmake_minimum_required(VERSION 3.16)
# C is enabled because PCL's VTK config needs it (front-ends use PCL).
project(lvicalib VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# -march=native stays off (STYLE.md section 5): mixed with Debian's PCL it
# breaks Eigen alignment.
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# tools/test.sh --sanitize: AddressSanitizer and UndefinedBehaviorSanitizer
# over the project's code (Debian's libraries stay uninstrumented). UB is
# fatal, so a finding fails its test.
option(LVICALIB_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(LVICALIB_SANITIZE)
  # Under ASan Eigen switches to its own aligned allocator (it defines
  # EIGEN_MALLOC_ALREADY_ALIGNED 0 when __SANITIZE_ADDRESS__ is set), while
  # Debian's PCL, built without ASan, allocates Eigen members with plain
  # malloc; a PCL object freed in our code then reads the byte before the
  # block (ASan: heap-buffer-overflow in handmade_aligned_free, from
  # pcl::VoxelGridCovariance<>::Leaf in lidar_frontend_test). glibc's malloc
  # is 16-byte aligned on x86-64, all that SSE2 Eigen needs (no -march=native,
  # STYLE.md section 5), so both sides use it.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  # -g1 (after RelWithDebInfo's -g, so it wins): the function names and line
  # tables a sanitizer report needs. Full -g made build-sanitize/ 4.5 GB, a
  # third of what a CI machine with little free disk could hold (CI stop 20
  # failed with "No space left on device").
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# tools/fuzz.sh: libFuzzer targets (fuzz/) with ASan and UBSan; clang only.
option(LVICALIB_FUZZ "Build the libFuzzer targets of fuzz/ (clang)" OFF)
if(LVICALIB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LVICALIB_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)  # as for LVICALIB_SANITIZE
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree registration)
find_package(yaml-cpp REQUIRED)
# ROS 2 bags in sqlite3 storage (io/rosbag2.h) and MCAP (io/mcap.h: zstd
# and lz4 chunks, zlib's CRC-32).
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# PNG frames inflated in one call (io/png_decoder.h).
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
find_package(Threads REQUIRED)
# OpenMP (GCC's libgomp) runs the batch's per-sweep work (deskew, filter,
# board plane) on all cores; without it (e.g. clang without libomp, the fuzz
# build) on one, with the same results (each sweep's work is its own).
find_package(OpenMP COMPONENTS CXX)

# glog and gflags: Debian ships CMake configs for both; fall back to the bare
# libraries if a config is missing.
find_package(glog QUIET)
if(NOT TARGET glog::glog)
  find_library(GLOG_LIBRARY glog REQUIRED)
  add_library(glog::glog UNKNOWN IMPORTED)
  set_target_properties(glog::glog PROPERTIES IMPORTED_LOCATION ${GLOG_LIBRARY})
endif()
find_library(GFLAGS_LIBRARY gflags REQUIRED)

# ROS1 bag storage without a ROS runtime. Debian's rosbag_storage CMake config
# pulls in ROS 2 ament files and fails, so the libraries are linked directly;
# Debian's rosbag/bag.h includes the ROS 2 pluginlib headers, hence the extra
# include directories.
set(LVICALIB_ROS_LIBS rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4 bz2)
set(LVICALIB_ROS_LIBRARIES "")
foreach(lib ${LVICALIB_ROS_LIBS})
  find_library(LVICALIB_ROS_${lib} ${lib} REQUIRED)
  list(APPEND LVICALIB_ROS_LIBRARIES ${LVICALIB_ROS_${lib}})
endforeach()
add_library(lvicalib_ros INTERFACE)
target_link_libraries(lvicalib_ros INTERFACE ${LVICALIB_ROS_LIBRARIES})
target_include_directories(lvicalib_ros SYSTEM INTERFACE
  /usr/include/pluginlib /usr/include/class_loader /usr/include/rcpputils
  /usr/include/rcutils /usr/include/ament_index_cpp)

# ---------------------------------------------------------------- libraries
# lvicalib_core: Eigen + glog only (geometry, time, data model, status).
add_library(lvicalib_core
  src/core/pose_trajectory.cc
  src/core/progress.cc
  src/core/output_files.cc
  src/core/camera_model.cc
  src/core/imu_integration.cc
  src/core/still_detection.cc)
target_include_directories(lvicalib_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lvicalib_core PUBLIC Eigen3::Eigen glog::glog)

# lvicalib_residuals: the three residual families with analytic Jacobians,
# shared by the EKF and the Ceres factors (DESIGN.md section 4).
add_library(lvicalib_residuals
  src/residuals/camera_imu_reprojection.cc
  src/residuals/lidar_imu_pose.cc
  src/residuals/camera_lidar_plane.cc)
target_link_libraries(lvicalib_residuals PUBLIC lvicalib_core)

# lvicalib_ekf: the paper's error-state EKF (the filtered solution).
add_library(lvicalib_ekf
  src/ekf/imu_propagation.cc
  src/ekf/initialization.cc
  src/ekf/extrinsic_ekf.cc
  src/ekf/innovation_scale.cc)
target_link_libraries(lvicalib_ekf PUBLIC lvicalib_core lvicalib_residuals)

# lvicalib_yaml: reading a YAML file that may be hostile (size cap, one
# linear check of keys and aliases, then yaml-cpp's tree); shared by the
# configuration loaders, the rosbag2 reader and the report.
add_library(lvicalib_yaml src/yaml/checked_yaml.cc)
target_link_libraries(lvicalib_yaml PUBLIC lvicalib_core yaml-cpp)

# lvicalib_config: Kalibr-style and rig YAML files (yaml-cpp kept private).
add_library(lvicalib_config
  src/config/yaml_fields.cc
  src/config/camchain.cc
  src/config/imu_config.cc
  src/config/target_config.cc
  src/config/rig_config.cc
  src/config/ground_truth.cc)
# rig_config reads the per-point time spec with lvicalib_io's parsers.
target_link_libraries(lvicalib_config PUBLIC lvicalib_core lvicalib_io PRIVATE lvicalib_yaml yaml-cpp)

# lvicalib_io: ROS 1 bags, ROS 2 bags (sqlite3), folders, PointCloud2 and
# image decoding.
add_library(lvicalib_io
  src/io/pointcloud_decoder.cc
  src/io/pointcloud_encoder.cc
  src/io/image_decode.cc
  src/io/png_decoder.cc
  src/io/bag_reader.cc
  src/io/bag_record_check.cc
  src/io/bag_writer.cc
  src/io/folder_reader.cc
  src/io/pcd_reader.cc
  src/io/recording_summary.cc
  src/io/stream_common.cc
  src/io/sweep_store.cc
  src/io/ros2_messages.cc
  src/io/rosbag2_reader.cc
  src/io/rosbag2_writer.cc
  src/io/recording_writer.cc
  src/io/mcap_reader.cc
  src/io/mcap_writer.cc)
target_link_libraries(lvicalib_io
  PUBLIC lvicalib_core
  PRIVATE lvicalib_ros lvicalib_yaml ${OpenCV_LIBS} Threads::Threads SQLite::SQLite3 yaml-cpp ZLIB::ZLIB PkgConfig::ZSTD
          PkgConfig::LZ4 PkgConfig::DEFLATE)
if(OpenMP_CXX_FOUND)
  # The bag record walk's compressed chunks, decompressed in parallel
  # (io/bag_record_check.cc).
  target_link_libraries(lvicalib_io PRIVATE OpenMP::OpenMP_CXX)
endif()

# lvicalib_frontend: board detection and PnP (camera); deskew, scan matching
# and board planes (LiDAR). OpenCV and PCL stay private.
add_library(lvicalib_frontend
  src/frontend/camera/board_pose.cc
  src/frontend/camera/board_detector.cc
  src/frontend/camera/aprilgrid_detector.cc
  src/frontend/camera/aprilgrid_pattern.cc
  src/frontend/camera/board_order.cc
  src/frontend/camera/camera_frontend.cc
  src/frontend/camera/overlay.cc
  src/frontend/lidar/scan_preprocess.cc
  src/frontend/lidar/scan_matcher.cc
  src/frontend/lidar/board_plane.cc)
target_link_libraries(lvicalib_frontend
  PUBLIC lvicalib_core lvicalib_residuals lvicalib_io lvicalib_config
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d ${PCL_LIBRARIES} Threads::Threads
          PkgConfig::APRILTAG)
if(OpenMP_CXX_FOUND)
  # The point-to-plane solve's point loop (ScanMatcherOptions::threads).
  target_link_libraries(lvicalib_frontend PRIVATE OpenMP::OpenMP_CXX)
endif()
target_include_directories(lvicalib_frontend SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(lvicalib_frontend PRIVATE ${PCL_DEFINITIONS})

# lvicalib_sim: the simulator (the embedded default data set).
add_library(lvicalib_sim
  src/sim/scenario.cc
  src/sim/rig_motion.cc
  src/sim/scene.cc
  src/sim/sensors.cc
  src/sim/camera_renderer.cc
  src/sim/scenario_files.cc
  src/sim/random_rig.cc
  src/sim/simulator.cc)
target_link_libraries(lvicalib_sim
  PUBLIC lvicalib_core lvicalib_io
  PRIVATE lvicalib_config lvicalib_frontend yaml-cpp opencv_core opencv_imgproc Threads::Threads)

# lvicalib_factors: the Ceres cost functions and manifolds (STYLE.md section 3).
add_library(lvicalib_factors
  factors/imu_preintegration.cc
  factors/imu_preintegration_factor.cc
  factors/bias_random_walk_factor.cc
  factors/camera_imu_reprojection_factor.cc
  factors/lidar_imu_pose_factor.cc
  factors/lidar_imu_pose_drift_factor.cc
  factors/scan_drift_walk_factor.cc
  factors/camera_lidar_plane_factor.cc
  factors/extrinsic_prior_factor.cc)
target_link_libraries(lvicalib_factors PUBLIC lvicalib_residuals Ceres::ceres)
target_include_directories(lvicalib_factors PUBLIC ${CMAKE_SOURCE_DIR})

# lvicalib_calib: the calibration pipeline (initialization, the filter's pass
# over a recording, the daisy chain).
add_library(lvicalib_calib
  src/calib/lidar_odometry.cc
  src/calib/extrinsic_init.cc
  src/calib/time_offset_init.cc
  src/calib/imu_gaps.cc
  src/calib/quality_checks.cc
  src/calib/calibration_data.cc
  src/calib/measurement_models.cc
  src/calib/filter_initial_state.cc
  src/calib/filter_driver.cc
  src/calib/extrinsic_filter_run.cc
  src/calib/calibration_report.cc
  src/calib/truth_consistency.cc
  src/calib/sweep_rematch.cc
  src/calib/batch_problem.cc
  src/calib/batch_marginals.cc
  src/calib/information_bound.cc
  src/calib/batch_refinement.cc
  src/calib/calibrate.cc
  src/calib/estimation_settings.cc)
target_link_libraries(lvicalib_calib PUBLIC lvicalib_frontend lvicalib_ekf lvicalib_io lvicalib_config
  PRIVATE lvicalib_factors)
if(OpenMP_CXX_FOUND)
  target_link_libraries(lvicalib_calib PRIVATE OpenMP::OpenMP_CXX)
endif()

# lvicalib_report: what calibrate writes (results.yaml, timings.yaml, the
# filter's history, the table, the files other tools read) and report.html
# and report.pdf (report/plot.h draws with Cairo; its headers only in
# src/report/plot.cc).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(lvicalib_report
  src/report/results_files.cc
  src/report/calibration_exports.cc
  src/report/plot.cc
  src/report/report_data.cc
  src/report/report_writer.cc
  src/report/study_report.cc)
target_link_libraries(lvicalib_report PUBLIC lvicalib_calib PRIVATE PkgConfig::CAIRO lvicalib_yaml yaml-cpp opencv_core opencv_imgproc opencv_imgcodecs)

# lvicalib_cli: the subcommands (flags live here only).
add_library(lvicalib_cli
  src/cli/commands.cc
  src/cli/common_flags.cc
  src/cli/log_routing.cc
  src/cli/info_command.cc
  src/cli/simulate_command.cc
  src/cli/detect_command.cc
  src/cli/calibrate_command.cc
  src/cli/report_command.cc
  src/cli/study_report_command.cc)
target_link_libraries(lvicalib_cli
  PUBLIC lvicalib_io lvicalib_config lvicalib_sim lvicalib_frontend lvicalib_ekf lvicalib_calib lvicalib_report
  ${GFLAGS_LIBRARY})

add_executable(lvicalib src/cli/main.cc)
target_link_libraries(lvicalib PRIVATE lvicalib_cli ${GFLAGS_LIBRARY})

# ------------------------------------------------------------------ install
# `cmake --install build [--prefix P]`: the binary, the configs (rig example
# and simulator scenarios, where `simulate` looks for a relative --scenario
# not found from the working folder), the README, LICENSE and docs.
# `cpack --config build/CPackConfig.cmake`: a .deb with its Debian
# dependencies computed from the binary's shared libraries (dpkg-shlibdeps).
include(GNUInstallDirs)
install(TARGETS lvicalib RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY configs DESTINATION ${CMAKE_INSTALL_DATADIR}/lvicalib)
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lvicalib)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "Joint extrinsic and temporal calibration of a 3D spinning LiDAR, an IMU and a camera")
set(CPACK_PACKAGE_CONTACT "lvicalib developers")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The report's text is drawn in DejaVu Sans (src/report/plot.cc): a font,
# not a shared library, so dpkg-shlibdeps cannot find it.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "fonts-dejavu-core")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)

if(LVICALIB_FUZZ)
  add_subdirectory(fuzz)
endif()

# -------------------------------------------------------------------- tests
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(benchmark_FOUND)
  add_subdirectory(benchmarks)
endif()

# Real data the tests read is vendored under tests/data/real (each set with
# its PROVENANCE.md and license); nothing here reads outside the repository.
# A missing file fails the test that needs it. Data whose license is not
# compatible with the project's is opt-in: extra_data_test runs it when
# LVICALIB_EXTRA_DATA names its folder and is reported as skipped otherwise.
find_program(LVICALIB_DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH)

function(lvicalib_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    LVICALIB_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    LVICALIB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    LVICALIB_BINARY="$<TARGET_FILE:lvicalib>"
    LVICALIB_DEBIAN_PYTHON="${LVICALIB_DEBIAN_PYTHON}")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${name} COMMAND ${name})
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

lvicalib_test(lie_test SOURCES core/lie_test.cc core/pose_trajectory_test.cc core/output_files_test.cc LIBS lvicalib_core)
lvicalib_test(pointcloud_test SOURCES io/pointcloud_test.cc LIBS lvicalib_io)
lvicalib_test(image_decode_test SOURCES io/image_decode_test.cc LIBS lvicalib_io ${OpenCV_LIBS})
lvicalib_test(png_decoder_test SOURCES io/png_decoder_test.cc LIBS lvicalib_io ${OpenCV_LIBS} PkgConfig::DEFLATE)
lvicalib_test(bag_io_test SOURCES io/bag_io_test.cc io/test_bags.cc LIBS lvicalib_io)
lvicalib_test(rosbag2_test SOURCES io/rosbag2_test.cc io/test_bags.cc LIBS lvicalib_io SQLite::SQLite3)
lvicalib_test(mcap_test SOURCES io/mcap_test.cc io/test_bags.cc LIBS lvicalib_io)
lvicalib_test(sweep_store_test SOURCES io/sweep_store_test.cc io/test_bags.cc LIBS lvicalib_io)
lvicalib_test(folder_reader_test SOURCES io/folder_reader_test.cc io/test_bags.cc LIBS lvicalib_io ${OpenCV_LIBS})
lvicalib_test(real_clouds_test SOURCES io/real_clouds_test.cc io/test_bags.cc LIBS lvicalib_io)
lvicalib_test(config_test SOURCES config/config_test.cc io/test_bags.cc LIBS lvicalib_config lvicalib_io)
lvicalib_test(cli_test SOURCES cli/info_command_test.cc cli/study_report_command_test.cc io/test_bags.cc LIBS lvicalib_io)
add_dependencies(cli_test lvicalib)
lvicalib_test(simulator_test SOURCES sim/simulator_test.cc io/test_bags.cc
              LIBS lvicalib_sim lvicalib_io lvicalib_config opencv_core opencv_calib3d)
lvicalib_test(camera_model_test SOURCES core/camera_model_test.cc LIBS lvicalib_core)
lvicalib_test(board_pose_test SOURCES frontend/board_pose_test.cc frontend/plane_covariance_test.cc LIBS lvicalib_frontend)
lvicalib_test(camera_frontend_test SOURCES frontend/camera_frontend_test.cc frontend/aprilgrid_test.cc io/test_bags.cc
              LIBS lvicalib_frontend lvicalib_sim opencv_core)
lvicalib_test(lidar_frontend_test SOURCES frontend/lidar_frontend_test.cc io/test_bags.cc
              LIBS lvicalib_frontend lvicalib_sim)
lvicalib_test(extra_data_test SOURCES frontend/extra_data_test.cc LIBS lvicalib_frontend lvicalib_io)
set_tests_properties(extra_data_test PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
lvicalib_test(detect_command_test SOURCES cli/detect_command_test.cc io/test_bags.cc LIBS lvicalib_io)
add_dependencies(detect_command_test lvicalib)
lvicalib_test(residuals_test SOURCES residuals/residuals_test.cc residuals/acfr_plane_test.cc LIBS lvicalib_residuals)
lvicalib_test(ekf_test SOURCES ekf/imu_propagation_test.cc ekf/initialization_test.cc ekf/extrinsic_ekf_test.cc ekf/innovation_scale_test.cc LIBS lvicalib_ekf lvicalib_sim)
lvicalib_test(calibrate_command_test SOURCES cli/calibrate_command_test.cc io/test_bags.cc
              LIBS lvicalib_io lvicalib_config yaml-cpp)
add_dependencies(calibrate_command_test lvicalib)
lvicalib_test(report_test SOURCES report/report_test.cc report/calibration_exports_test.cc io/test_bags.cc
              LIBS lvicalib_report opencv_core opencv_imgcodecs)
lvicalib_test(calib_test SOURCES calib/extrinsic_chain_test.cc calib/time_offset_init_test.cc calib/truth_consistency_test.cc
              calib/estimation_settings_test.cc calib/scan_noise_split_test.cc calib/plane_noise_model_test.cc
              calib/plane_distance_slope_test.cc io/test_bags.cc
              LIBS lvicalib_calib lvicalib_factors)
# The library entry point in process (simulates with the binary first).
lvicalib_test(calibrate_test SOURCES calib/calibrate_test.cc io/test_bags.cc LIBS lvicalib_calib)
add_dependencies(calibrate_test lvicalib)
lvicalib_test(factors_test SOURCES factors/factors_test.cc LIBS lvicalib_factors lvicalib_sim GTest::gmock)

# Three short random rigs through the study runner (tools/study.sh, GNU
# parallel): each must calibrate, be refused with a reason, or be marked
# suspect; none may end confidently wrong (exit 0 with the truth outside
# 3 sigma), which fails the summary's exit code.
add_test(NAME random_rig_study
         COMMAND ${CMAKE_COMMAND} -E env LVICALIB_BIN=$<TARGET_FILE:lvicalib>
                 bash ${CMAKE_SOURCE_DIR}/tools/study.sh 3 ${CMAKE_CURRENT_BINARY_DIR}/random_rig_study
                 --jobs 1 --duration 20)
set_tests_properties(random_rig_study PROPERTIES LABELS "slow" TIMEOUT 900)

# The covariances against Monte Carlo (tools/consistency.sh): 6 noise draws
# of the short suite, every mode; the camera-IMU mean NEES (filtered and
# smoothed) must lie inside the two-sided 95 % chi-square band, and no
# solution with the LiDAR above it (tools/consistency_summary.py, CHECKS).
add_test(NAME nees_consistency
         COMMAND ${CMAKE_COMMAND} -E env LVICALIB_BIN=$<TARGET_FILE:lvicalib>
                 bash ${CMAKE_SOURCE_DIR}/tools/consistency.sh 6 ${CMAKE_CURRENT_BINARY_DIR}/nees_consistency
                 --jobs 1 --check)
set_tests_properties(nees_consistency PROPERTIES LABELS "slow" TIMEOUT 900)

# The malformed-input corpus (tests/data/malformed/, MANIFEST.tsv): every
# case through info, detect and calibrate with the real binary; each must be
# refused with a message naming its file, topic, key or line, within 30 s,
# by exit code (never a signal), writing nothing.
add_test(NAME malformed_corpus_test
         COMMAND ${LVICALIB_DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/malformed_corpus_test.py
                 $<TARGET_FILE:lvicalib>)
set_tests_properties(malformed_corpus_test PROPERTIES TIMEOUT 600)

# The subset CI runs under ASan and UBSan (tools/test.sh --sanitize -L
# sanitize): every test but the end-to-end simulate/detect/calibrate runs,
# which take 3-10x longer instrumented and reach the same parsers and
# estimators that the subset and the malformed corpus cover.
set_tests_properties(lie_test pointcloud_test image_decode_test png_decoder_test bag_io_test sweep_store_test folder_reader_test
                     real_clouds_test config_test cli_test camera_model_test board_pose_test
                     camera_frontend_test lidar_frontend_test residuals_test ekf_test calib_test
                     factors_test malformed_corpus_test report_test rosbag2_test mcap_test
                     PROPERTIES LABELS sanitize)

# The inputs the fuzzers found (tests/data/fuzz_regressions/<target>/),
# replayed through the fuzz targets' own code with fuzz/replay_main.cc in
# the ordinary build: each failed once (crash, UB, out-of-memory or timeout) and must
# now run clean. FuzzedDataProvider.h comes with clang's libclang-rt-14-dev
# (tools/install_deps.sh installs it).
file(GLOB LVICALIB_CLANG_INCLUDE_DIRS /usr/lib/llvm-*/lib/clang/*/include)
find_path(LVICALIB_FUZZED_DATA_PROVIDER_DIR fuzzer/FuzzedDataProvider.h HINTS ${LVICALIB_CLANG_INCLUDE_DIRS})
if(NOT LVICALIB_FUZZED_DATA_PROVIDER_DIR)
  message(FATAL_ERROR "fuzzer/FuzzedDataProvider.h not found: install libclang-rt-14-dev (tools/install_deps.sh)")
endif()
# Only that header, not clang's whole resource folder (its stddef.h is not gcc's).
configure_file(${LVICALIB_FUZZED_DATA_PROVIDER_DIR}/fuzzer/FuzzedDataProvider.h
               ${CMAKE_CURRENT_BINARY_DIR}/fuzz_include/fuzzer/FuzzedDataProvider.h COPYONLY)
set(LVICALIB_REPLAYS "")
# Each target with a regression folder; the YAML targets share one source
# (LVICALIB_FUZZ_LOADER: 1 camchain, 2 imu, 3 target, 4 rig, 5 ground truth).
set(LVICALIB_LOADER_camchain_yaml 1)
set(LVICALIB_LOADER_rig_yaml 4)
foreach(target bag folder pcd pointcloud image ros2_message mcap camchain_yaml rig_yaml)
  if(DEFINED LVICALIB_LOADER_${target})
    set(source config_fuzzer.cc)
  else()
    set(source ${target}_fuzzer.cc)
  endif()
  add_executable(${target}_replay ${CMAKE_SOURCE_DIR}/fuzz/${source} ${CMAKE_SOURCE_DIR}/fuzz/replay_main.cc)
  target_include_directories(${target}_replay PRIVATE ${CMAKE_SOURCE_DIR}/fuzz)
  target_include_directories(${target}_replay SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/fuzz_include)
  target_link_libraries(${target}_replay PRIVATE lvicalib_io lvicalib_config lvicalib_ros)
  if(DEFINED LVICALIB_LOADER_${target})
    target_compile_definitions(${target}_replay PRIVATE LVICALIB_FUZZ_LOADER=${LVICALIB_LOADER_${target}})
  endif()
  add_test(NAME fuzz_regression_${target}
           COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/data/fuzz_regressions/${target}_fuzzer)
  list(APPEND LVICALIB_REPLAYS fuzz_regression_${target})
endforeach()
# A timeout the fuzzer found must now end in time, too (60 s: the replays
# take well under a second, under ASan too).
set_tests_properties(${LVICALIB_REPLAYS} PROPERTIES LABELS sanitize TIMEOUT 60)

# cmake --install and the .deb (CPack): the installed binary runs elsewhere,
# and the package declares its Debian dependencies.
add_test(NAME install_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})

# ctest -j runs tests side by side: OpenMP's idle threads then sleep instead
# of spinning on the cores another test needs (results unchanged). Measured:
# random_rig_study took 209 s beside calibrate_command_test with spinning
# threads, 104 s before the matcher used OpenMP.
get_property(lvicalib_all_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${lvicalib_all_tests} PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")

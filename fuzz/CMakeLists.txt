# libFuzzer targets (clang only): cmake -DLVICALIB_FUZZ=ON with
# CC=clang CXX=clang++; tools/fuzz.sh builds and runs them. The whole build
# is instrumented with -fsanitize=fuzzer-no-link,address,undefined (set in the
# top-level CMakeLists.txt); only the targets link the fuzzer's main.
function(lvicalib_fuzzer name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  add_dependencies(lvicalib_fuzzers ${name})
endfunction()

add_custom_target(lvicalib_fuzzers)
lvicalib_fuzzer(bag_fuzzer bag_fuzzer.cc lvicalib_io lvicalib_ros)
lvicalib_fuzzer(folder_fuzzer folder_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(pointcloud_fuzzer pointcloud_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(image_fuzzer image_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(pcd_fuzzer pcd_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(rosbag2_fuzzer rosbag2_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(ros2_message_fuzzer ros2_message_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(mcap_fuzzer mcap_fuzzer.cc lvicalib_io)
lvicalib_fuzzer(mcap_chunk_fuzzer mcap_chunk_fuzzer.cc lvicalib_io PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
set(loader_index 1)
foreach(loader camchain imu target rig ground_truth)
  lvicalib_fuzzer(${loader}_yaml_fuzzer config_fuzzer.cc lvicalib_config lvicalib_io)
  target_compile_definitions(${loader}_yaml_fuzzer PRIVATE LVICALIB_FUZZ_LOADER=${loader_index})
  math(EXPR loader_index "${loader_index} + 1")
endforeach()

# libFuzzer targets (-DDC3DCD_BUILD_FUZZ=ON, clang only; the root CMakeLists instruments the
# engine with -fsanitize=fuzzer-no-link,address,undefined). Each reads one input format through
# the engine's own entry point and accepts only dc3dcd::Error as the outcome of bad input.
# Run: fuzz_las -max_total_time=60 -timeout=10 -rss_limit_mb=2048 corpus/las (seed.sh fills
# corpus/ from shared/data); crashes found are kept in tests/fuzz/regressions/<target>/ and
# replayed by tests/io/test_fuzz_regressions.cpp in the ordinary test suite.
function(dc3dcd_add_fuzzer name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

dc3dcd_add_fuzzer(fuzz_las)
dc3dcd_add_fuzzer(fuzz_ply)
dc3dcd_add_fuzzer(fuzz_xyz)
dc3dcd_add_fuzzer(fuzz_laz)
foreach(t fuzz_las fuzz_laz fuzz_ply fuzz_xyz)
  target_link_libraries(${t} PRIVATE dc3dcd_io)
endforeach()
dc3dcd_add_fuzzer(fuzz_class_schema)
target_link_libraries(fuzz_class_schema PRIVATE dc3dcd_eval)
dc3dcd_add_fuzzer(fuzz_mapping)
target_link_libraries(fuzz_mapping PRIVATE dc3dcd_review)
dc3dcd_add_fuzzer(fuzz_session)
target_link_libraries(fuzz_session PRIVATE dc3dcd_review)
dc3dcd_add_fuzzer(fuzz_json_preset ${PROJECT_SOURCE_DIR}/core/nn/model_config.cpp)
target_include_directories(fuzz_json_preset PRIVATE ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(fuzz_json_preset PRIVATE dc3dcd_common nlohmann_json::nlohmann_json)

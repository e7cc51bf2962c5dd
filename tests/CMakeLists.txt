# Tests are found by name: tests/<area>/test_*.cpp (label unit), tests/<area>/e2e_*.cpp (label e2e),
# tests/bench/bench_*.cpp (label bench, only with DC3DCD_BUILD_BENCH). Each is a plain executable on
# tests/support/testing.h (so they build without Qt) linked to dc3dcd_<area> when that library
# exists, else to the whole engine. The default test command runs all but bench.
# CTest gets one entry per TEST_CASE, `<exe>/<case>`, found after each link by `<exe> --list`
# (support/discover_cases.cmake), so a crash or a failure names its case. The executables in
# DC3DCD_ONE_PROCESS_TESTS (and the benchmarks) stay one entry: their cases share an expensive
# set-up (a simulated pair or city, a clustering) that one process per case would pay again for
# every case (e2e_cli_pipeline: 225 s in one process, 393 s as one process per case, contended).
# No absolute path is compiled in (ccache then hits in another clone): the tests get the source,
# build and shared folders from the environment CTest sets (testing.h: sourceDir() & co).
option(DC3DCD_TEST_PER_CASE "One CTest entry per test case (OFF: one per executable)" ON)
set(DC3DCD_ONE_PROCESS_TESTS e2e_apply_mapping e2e_cli_pipeline test_change_map_export test_city_simulator)
add_library(dc3dcd_testing STATIC support/testing_main.cpp)
target_include_directories(dc3dcd_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

function(dc3dcd_add_test file label)
  get_filename_component(name ${file} NAME_WE)
  get_filename_component(dir ${file} DIRECTORY)
  get_filename_component(area ${dir} NAME)
  add_executable(${name} ${file})
  if(TARGET dc3dcd_${area})
    target_link_libraries(${name} PRIVATE dc3dcd_${area} dc3dcd_testing)
  else()
    target_link_libraries(${name} PRIVATE dc3dcd_core dc3dcd_testing)
  endif()
  set(env "DC3DCD_SHARED_DIR=${DC3DCD_SHARED_DIR};DC3DCD_SOURCE_DIR=${PROJECT_SOURCE_DIR};DC3DCD_BINARY_DIR=${PROJECT_BINARY_DIR};DC3DCD_CLI=$<TARGET_FILE:dc3dcd>")
  if(NOT DC3DCD_TEST_PER_CASE OR label STREQUAL "bench" OR name IN_LIST DC3DCD_ONE_PROCESS_TESTS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 900 SKIP_RETURN_CODE 77 ENVIRONMENT "${env}")
    return()
  endif()
  set(cases ${CMAKE_CURRENT_BINARY_DIR}/${name}_cases.cmake)
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${name}_props.txt
    CONTENT "LABELS ${label} TIMEOUT 900 SKIP_RETURN_CODE 77 ENVIRONMENT [==[${env}]==]")
  add_custom_command(TARGET ${name} POST_BUILD BYPRODUCTS ${cases}
    COMMAND ${CMAKE_COMMAND} -D EXE=$<TARGET_FILE:${name}> -D NAME=${name}
      -D PROPS=${CMAKE_CURRENT_BINARY_DIR}/${name}_props.txt -D OUT=${cases}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/support/discover_cases.cmake
    VERBATIM)
  # Until the executable is built, one entry says so (as gtest_discover_tests does).
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake
    "if(EXISTS [==[${cases}]==])\n  include([==[${cases}]==])\nelse()\n  add_test(${name}_NOT_BUILT ${name}_NOT_BUILT)\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake)
endfunction()

if(DC3DCD_BUILD_TESTS)
  file(GLOB unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
  file(GLOB e2e_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/e2e_*.cpp)
  foreach(t ${unit_tests})
    dc3dcd_add_test(${t} unit)
  endforeach()
  foreach(t ${e2e_tests})
    dc3dcd_add_test(${t} e2e)
  endforeach()
endif()
if(DC3DCD_BUILD_BENCH)
  file(GLOB bench_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.cpp)
  foreach(t ${bench_tests})
    dc3dcd_add_test(${t} bench)
  endforeach()
endif()

# The studio's tests (label ui): QtTest executables tests/ui/ui_*.cpp on dc3dcd_ui (+ the shared
# tests/ui/ui_support.cpp). They open windows and render, so packaging/test.sh runs them under
# xvfb-run; nothing else needs a display.
if(DC3DCD_BUILD_TESTS AND TARGET dc3dcd_ui)
  file(GLOB ui_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ui/ui_*.cpp)
  list(FILTER ui_tests EXCLUDE REGEX "ui_support\\.cpp$")
  foreach(t ${ui_tests})
    get_filename_component(name ${t} NAME_WE)
    add_executable(${name} ${t} ${CMAKE_CURRENT_SOURCE_DIR}/ui/ui_support.cpp)
    set_target_properties(${name} PROPERTIES AUTOMOC ON)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ui)
    target_link_libraries(${name} PRIVATE dc3dcd_ui Qt5::Test)
    target_compile_definitions(${name} PRIVATE DC3DCD_SHARED_DIR="${DC3DCD_SHARED_DIR}"
      DC3DCD_BINARY_DIR="${PROJECT_BINARY_DIR}" DC3DCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    vtk_module_autoinit(TARGETS ${name} MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
      VTK::RenderingCore VTK::InteractionStyle VTK::GUISupportQt)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS ui TIMEOUT 900
      ENVIRONMENT "DC3DCD_SHARED_DIR=${DC3DCD_SHARED_DIR};DC3DCD_CLI=$<TARGET_FILE:dc3dcd>;QT_QPA_PLATFORM=xcb")
  endforeach()
endif()

# The studio's benchmark (tests/bench/bench_studio.cpp) drives the window: with the studio built it
# links dc3dcd_ui and runs under xvfb-run like the ui tests; without it, it prints "skipped".
if(DC3DCD_BUILD_BENCH AND TARGET dc3dcd_ui AND TARGET bench_studio)
  target_link_libraries(bench_studio PRIVATE dc3dcd_ui Qt5::Test)
  target_include_directories(bench_studio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ui)
  vtk_module_autoinit(TARGETS bench_studio MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
    VTK::RenderingCore VTK::InteractionStyle VTK::GUISupportQt)
  set_property(TEST bench_studio APPEND PROPERTY ENVIRONMENT "QT_QPA_PLATFORM=xcb")
endif()
# bench_studio_train (the event loop while the studio trains) also takes ui_support's simulated
# pair and tiny preset.
if(DC3DCD_BUILD_BENCH AND TARGET dc3dcd_ui AND TARGET bench_studio_train)
  target_sources(bench_studio_train PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ui/ui_support.cpp)
  target_link_libraries(bench_studio_train PRIVATE dc3dcd_ui Qt5::Test)
  target_include_directories(bench_studio_train PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ui)
  target_compile_definitions(bench_studio_train PRIVATE DC3DCD_BINARY_DIR="${PROJECT_BINARY_DIR}"
    DC3DCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  vtk_module_autoinit(TARGETS bench_studio_train MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
    VTK::RenderingCore VTK::InteractionStyle VTK::GUISupportQt)
  set_property(TEST bench_studio_train APPEND PROPERTY ENVIRONMENT "QT_QPA_PLATFORM=xcb")
endif()

# test_dsm reads its GeoTIFFs and PNGs back through GDAL when the build has the GDAL module.
if(TARGET test_dsm AND TARGET dc3dcd-gdal)
  find_package(GDAL REQUIRED)
  target_link_libraries(test_dsm PRIVATE GDAL::GDAL)
  target_compile_definitions(test_dsm PRIVATE DC3DCD_TEST_GDAL=1)
endif()

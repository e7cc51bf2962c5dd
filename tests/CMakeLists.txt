# Tests are found by name: tests/<area>/test_*.cpp (label unit), tests/<area>/e2e_*.cpp (label e2e),
# tests/bench/bench_*.cpp (label bench, only with DC3DCD_BUILD_BENCH). Each is a plain executable on
# tests/support/testing.h (so they build without Qt) linked to dc3dcd_<area> when that library
# exists, else to the whole engine. The default test command runs all but bench.
add_library(dc3dcd_testing STATIC support/testing_main.cpp)
target_include_directories(dc3dcd_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(dc3dcd_testing PRIVATE DC3DCD_SHARED_DIR="${DC3DCD_SHARED_DIR}")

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
  target_compile_definitions(${name} PRIVATE DC3DCD_SHARED_DIR="${DC3DCD_SHARED_DIR}"
    DC3DCD_BINARY_DIR="${PROJECT_BINARY_DIR}" DC3DCD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS ${label} TIMEOUT 900
    ENVIRONMENT "DC3DCD_SHARED_DIR=${DC3DCD_SHARED_DIR};DC3DCD_CLI=$<TARGET_FILE:dc3dcd>")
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

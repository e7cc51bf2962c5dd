# dc3dcd: the headless command line. Thin: option parsing, wiring, exit codes. It links the
# Torch-free engine whole and exports it (ENABLE_EXPORTS); the commands that need LibTorch (train,
# predict, run, demo) and VTK (render) are shared modules in lib/dc3dcd/ beside it that it loads
# on first use (cli/command_modules.h) and that take the engine from it: `dc3dcd info` does not
# pay LibTorch's ~0.7 s of loading and relocation.
set(DC3DCD_NETWORK_CLI_SOURCES cli/cmd_train.cpp cli/cmd_predict.cpp cli/cmd_run.cpp cli/cmd_demo.cpp
  cli/cmd_refine.cpp cli/cmd_dsm_network.cpp cli/network_module.cpp)
set(DC3DCD_RENDER_CLI_SOURCES cli/cmd_render.cpp cli/render_module.cpp)
file(GLOB DC3DCD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
foreach(f ${DC3DCD_NETWORK_CLI_SOURCES} ${DC3DCD_RENDER_CLI_SOURCES})
  list(REMOVE_ITEM DC3DCD_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${f})
endforeach()
add_executable(dc3dcd ${DC3DCD_CLI_SOURCES})
set_target_properties(dc3dcd PROPERTIES ENABLE_EXPORTS ON)
set(whole "")
foreach(area ${DC3DCD_LIGHT_AREAS})
  get_target_property(type ${area} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    list(APPEND whole $<TARGET_FILE:${area}>)
  endif()
endforeach()
# Every object of the Torch-free areas, so that whatever a module uses is in the executable.
target_link_options(dc3dcd PRIVATE LINKER:--whole-archive ${whole} LINKER:--no-whole-archive)
target_link_libraries(dc3dcd PRIVATE ${DC3DCD_LIGHT_AREAS} CLI11::CLI11 nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
target_compile_definitions(dc3dcd PRIVATE DC3DCD_VERSION="${PROJECT_VERSION}")

# A module: its own sources plus the named archives (position-independent), everything else left
# undefined for the executable to provide at load time.
set(DC3DCD_MODULE_DIR ${PROJECT_BINARY_DIR}/lib/dc3dcd)
function(dc3dcd_cli_module name)
  cmake_parse_arguments(M "" "" "SOURCES;ARCHIVES;USES;LIBS" ${ARGN})
  add_library(${name}_objects OBJECT ${M_SOURCES})
  set_target_properties(${name}_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${name}_objects PRIVATE -Wall -Wextra -Wno-unused-parameter)
  target_include_directories(${name}_objects PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
  target_link_libraries(${name}_objects PRIVATE ${M_USES} CLI11::CLI11 nlohmann_json::nlohmann_json)
  add_library(${name} MODULE $<TARGET_OBJECTS:${name}_objects>)
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${DC3DCD_MODULE_DIR})
  set(files "")
  foreach(a ${M_ARCHIVES})
    list(APPEND files $<TARGET_FILE:${a}>)
    add_dependencies(${name} ${a})
  endforeach()
  target_link_libraries(${name} PRIVATE ${files} ${M_LIBS})
  add_dependencies(dc3dcd ${name})  # the executable is not complete without its modules
  install(TARGETS ${name} LIBRARY DESTINATION lib/dc3dcd COMPONENT cli)
endfunction()

dc3dcd_cli_module(dc3dcd-network SOURCES ${DC3DCD_NETWORK_CLI_SOURCES} USES dc3dcd_dl_workflow
  ARCHIVES ${DC3DCD_NETWORK_AREAS} LIBS ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
if(DC3DCD_BUILD_UI)
  dc3dcd_cli_module(dc3dcd-render SOURCES ${DC3DCD_RENDER_CLI_SOURCES} USES dc3dcd_render
    ARCHIVES dc3dcd_render LIBS VTK::RenderingOpenGL2 VTK::RenderingCore VTK::RenderingAnnotation
    VTK::RenderingFreeType VTK::IOImage VTK::CommonCore)
  vtk_module_autoinit(TARGETS dc3dcd-render_objects MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingCore)
endif()
if(DC3DCD_BUILD_UI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/studio/CMakeLists.txt)
  add_subdirectory(studio)
  # Beside dc3dcd, so both find <build>/share/dc3dcd and <build>/lib/dc3dcd as an install would.
  set_target_properties(dc3dcd-studio PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()
install(TARGETS dc3dcd RUNTIME DESTINATION bin COMPONENT cli)

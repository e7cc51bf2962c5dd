# dc3dcd: the headless command line. Thin: option parsing, wiring, exit codes.
file(GLOB DC3DCD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(dc3dcd ${DC3DCD_CLI_SOURCES})
target_link_libraries(dc3dcd PRIVATE dc3dcd_core CLI11::CLI11 nlohmann_json::nlohmann_json)
# `dc3dcd render` draws through dc3dcd_render (VTK, no Qt) when the UI is built; otherwise it only
# says that rendering is not built, and dc3dcd links no VTK.
if(DC3DCD_BUILD_UI)
  target_link_libraries(dc3dcd PRIVATE dc3dcd_render)
  target_compile_definitions(dc3dcd PRIVATE DC3DCD_HAVE_RENDER=1)
  vtk_module_autoinit(TARGETS dc3dcd MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType VTK::RenderingCore)
endif()
if(DC3DCD_BUILD_UI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/studio/CMakeLists.txt)
  add_subdirectory(studio)
endif()
install(TARGETS dc3dcd RUNTIME DESTINATION bin)

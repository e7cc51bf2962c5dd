# dc3dcd-studio: the desktop tool. Thin: arguments, the Qt application, the main window.
add_executable(dc3dcd-studio main.cpp)
target_link_libraries(dc3dcd-studio PRIVATE dc3dcd_ui)
target_compile_definitions(dc3dcd-studio PRIVATE DC3DCD_VERSION="${PROJECT_VERSION}")
vtk_module_autoinit(TARGETS dc3dcd-studio MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::RenderingCore VTK::InteractionStyle VTK::GUISupportQt)
install(TARGETS dc3dcd-studio RUNTIME DESTINATION bin)

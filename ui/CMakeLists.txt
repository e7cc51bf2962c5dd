# The studio's libraries. Both talk to the engine only through core's public headers and include no
# <torch/...> header.
# - dc3dcd_render: VTK only (no Qt): point colouring, the point scene, legends, offscreen snapshots.
#   Shared by the studio's views and `dc3dcd render`.
# - dc3dcd_ui: the Qt widgets (views, cluster table, main window, jobs in worker threads).
message(STATUS "dc3dcd: Qt ${Qt5Widgets_VERSION}, VTK ${VTK_VERSION} found: building the studio")

add_library(dc3dcd_render STATIC render/point_colors.cpp render/point_scene.cpp)
set_target_properties(dc3dcd_render PROPERTIES POSITION_INDEPENDENT_CODE ON)  # also in dc3dcd-render.so
target_include_directories(dc3dcd_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(dc3dcd_render PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(dc3dcd_render PUBLIC dc3dcd_cloud VTK::RenderingOpenGL2 VTK::RenderingCore
  VTK::RenderingAnnotation VTK::RenderingFreeType VTK::IOImage VTK::CommonCore)
vtk_module_autoinit(TARGETS dc3dcd_render MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::RenderingCore)

set(CMAKE_AUTOMOC ON)
file(GLOB DC3DCD_UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/views/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/jobs/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/studio/*.cpp)
file(GLOB DC3DCD_UI_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/views/*.h
  ${CMAKE_CURRENT_SOURCE_DIR}/jobs/*.h ${CMAKE_CURRENT_SOURCE_DIR}/studio/*.h)
add_library(dc3dcd_ui STATIC ${DC3DCD_UI_SOURCES} ${DC3DCD_UI_HEADERS})
target_include_directories(dc3dcd_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(dc3dcd_ui PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_compile_definitions(dc3dcd_ui PRIVATE DC3DCD_VERSION="${PROJECT_VERSION}")
target_link_libraries(dc3dcd_ui PUBLIC dc3dcd_render dc3dcd_core Qt5::Widgets Qt5::Concurrent
  VTK::GUISupportQt VTK::InteractionStyle VTK::RenderingOpenGL2 VTK::ChartsCore VTK::ViewsContext2D
  VTK::RenderingContext2D VTK::RenderingContextOpenGL2)
vtk_module_autoinit(TARGETS dc3dcd_ui MODULES VTK::RenderingOpenGL2 VTK::RenderingFreeType
  VTK::RenderingCore VTK::InteractionStyle VTK::GUISupportQt VTK::RenderingContextOpenGL2)

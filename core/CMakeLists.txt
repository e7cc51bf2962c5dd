# dc3dcd_core: the engine. Never includes Qt or VTK. Each concept folder lists its sources in its
# own sources.cmake (appending to DC3DCD_CORE_SOURCES), so areas grow without touching this file.
set(DC3DCD_CORE_SOURCES)
set(DC3DCD_TORCH_SOURCES)
foreach(area common cloud io sim geometry features cluster eval baselines nn train predict project)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${area}/sources.cmake OPTIONAL)
endforeach()

add_library(dc3dcd_core STATIC ${DC3DCD_CORE_SOURCES})
target_include_directories(dc3dcd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dc3dcd_core PUBLIC DC3DCD_VERSION="${PROJECT_VERSION}"
  PRIVATE DC3DCD_RESOURCES_DIR="${PROJECT_SOURCE_DIR}/resources")
target_compile_options(dc3dcd_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
target_link_libraries(dc3dcd_core
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX nanoflann::nanoflann nlohmann_json::nlohmann_json)
# Torch headers are expensive: the few files that include them (nn/, cluster/, train/, predict/
# list themselves in DC3DCD_TORCH_SOURCES) build in their own object library with a precompiled
# <torch/torch.h>; everything else in core never sees it.
if(DC3DCD_TORCH_SOURCES)
  add_library(dc3dcd_core_torch OBJECT ${DC3DCD_TORCH_SOURCES})
  target_include_directories(dc3dcd_core_torch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(dc3dcd_core_torch PRIVATE -Wall -Wno-unused-parameter)
  target_link_libraries(dc3dcd_core_torch PUBLIC Eigen3::Eigen ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX
    nanoflann::nanoflann nlohmann_json::nlohmann_json)
  target_compile_definitions(dc3dcd_core_torch PRIVATE DC3DCD_VERSION="${PROJECT_VERSION}"
    DC3DCD_RESOURCES_DIR="${PROJECT_SOURCE_DIR}/resources")
  target_precompile_headers(dc3dcd_core_torch PRIVATE <torch/torch.h>)
  target_sources(dc3dcd_core PRIVATE $<TARGET_OBJECTS:dc3dcd_core_torch>)
endif()

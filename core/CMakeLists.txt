# The engine: one static library per concept folder (dc3dcd_<area>), each built from the *.cpp of
# its folder and linked to the areas it may use; dc3dcd_core is all of them. Never includes Qt or
# VTK. Torch headers are expensive to compile: only the areas marked TORCH see them, through a
# precompiled <torch/torch.h>. PIC: the area also goes into a shared module (app/CMakeLists.txt).
# BLAS with the CBLAS interface: OpenBLAS (Debian libopenblas-dev), the library Debian's LibTorch
# runs its GEMMs on.
if(NOT BLA_VENDOR)
  set(BLA_VENDOR OpenBLAS)
endif()
find_package(BLAS REQUIRED)
find_path(DC3DCD_CBLAS_INCLUDE_DIR cblas.h PATH_SUFFIXES openblas-pthread openblas)
add_library(dc3dcd_blas INTERFACE)
target_include_directories(dc3dcd_blas INTERFACE ${DC3DCD_CBLAS_INCLUDE_DIR})
target_link_libraries(dc3dcd_blas INTERFACE BLAS::BLAS)

function(dc3dcd_area name)
  cmake_parse_arguments(A "TORCH;PIC" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT srcs)
    add_library(dc3dcd_${name} INTERFACE)
    target_include_directories(dc3dcd_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(dc3dcd_${name} INTERFACE ${A_DEPS})
    return()
  endif()
  add_library(dc3dcd_${name} STATIC ${srcs})
  target_include_directories(dc3dcd_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(dc3dcd_${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  # No absolute source path in a definition: it would change every object's hash in another clone
  # (no ccache hits). Resources are found at run time (common/resources.h).
  target_compile_definitions(dc3dcd_${name} PRIVATE DC3DCD_VERSION="${PROJECT_VERSION}")
  target_link_libraries(dc3dcd_${name} PUBLIC ${A_DEPS})
  if(A_TORCH)
    target_link_libraries(dc3dcd_${name} PUBLIC ${TORCH_LIBRARIES})
    target_precompile_headers(dc3dcd_${name} PRIVATE <torch/torch.h>)
  endif()
  if(A_PIC)
    set_target_properties(dc3dcd_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endfunction()

# The build tree looks like an install to common/resources.h: <build>/share/dc3dcd is the source
# tree's resources/ (binaries find it as <exe>/../share/dc3dcd; tests live in <build>/tests/).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/resources ${PROJECT_BINARY_DIR}/share/dc3dcd SYMBOLIC)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/ DESTINATION share/dc3dcd COMPONENT cli)

dc3dcd_area(common DEPS Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
# MPI (OpenMPI's libopenmpi-dev, optional): the module dc3dcd-mpi.so that common/process_group.cpp
# loads under mpirun only; the executable, the .deb and the studio never link MPI (not installed).
option(DC3DCD_BUILD_MPI "The MPI module for mpirun (needs libopenmpi-dev; OFF or absent: one process)" ON)
if(DC3DCD_BUILD_MPI)
  find_package(MPI QUIET COMPONENTS C)
endif()
if(DC3DCD_BUILD_MPI AND MPI_C_FOUND)
  add_library(dc3dcd-mpi MODULE common/mpi/mpi_module.cpp)
  target_compile_options(dc3dcd-mpi PRIVATE -Wall -Wextra -fvisibility=hidden)
  target_link_libraries(dc3dcd-mpi PRIVATE MPI::MPI_C)
  set_target_properties(dc3dcd-mpi PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/dc3dcd)
  add_dependencies(dc3dcd_common dc3dcd-mpi)  # whatever links the engine finds its MPI module
  message(STATUS "MPI ${MPI_C_VERSION}: mpirun -np N dc3dcd predict (dc3dcd-mpi.so)")
else()
  message(STATUS "No MPI module (DC3DCD_BUILD_MPI off, or libopenmpi-dev not found): mpirun with several ranks refused")
endif()
dc3dcd_area(cloud DEPS dc3dcd_common)
dc3dcd_area(io DEPS dc3dcd_cloud nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# PROJ (CRS comparison, reprojection, WKT from EPSG codes) is optional: its header at build time,
# libproj opened with dlopen on first use (io/crs.cpp): linking it would load ~40 libraries into
# every command's start-up.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(PROJ QUIET proj)
endif()
if(PROJ_FOUND)
  find_library(DC3DCD_PROJ_LIBRARY NAMES proj HINTS ${PROJ_LIBRARY_DIRS})
  get_filename_component(proj_real "${DC3DCD_PROJ_LIBRARY}" REALPATH)
  get_filename_component(proj_file "${proj_real}" NAME)
  string(REGEX MATCH "^libproj\\.so\\.[0-9]+" proj_soname "${proj_file}")
  if(NOT proj_soname)
    set(proj_soname "libproj.so")
  endif()
  set_source_files_properties(io/crs.cpp PROPERTIES
    COMPILE_DEFINITIONS "DC3DCD_HAVE_PROJ=1;DC3DCD_PROJ_SONAME=\"${proj_soname}\""
    INCLUDE_DIRECTORIES "${PROJ_INCLUDE_DIRS}")
  target_link_libraries(dc3dcd_io PUBLIC ${CMAKE_DL_LIBS})
  message(STATUS "PROJ ${PROJ_VERSION}: CRS comparison and --reproject (${proj_soname}, loaded on use)")
else()
  message(STATUS "PROJ not found: epochs in different CRSs are refused, no --reproject")
endif()
dc3dcd_area(sim DEPS dc3dcd_cloud OpenMP::OpenMP_CXX)
dc3dcd_area(geometry DEPS dc3dcd_cloud nanoflann::nanoflann OpenMP::OpenMP_CXX)
dc3dcd_area(features DEPS dc3dcd_geometry)
dc3dcd_area(eval DEPS dc3dcd_common nlohmann_json::nlohmann_json)
# The CPU thread policy (OpenMP, OpenBLAS, and the pools that register, e.g. LibTorch's): no Torch.
dc3dcd_area(compute DEPS OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
# k-means on OpenBLAS's sgemm (the same GEMM LibTorch called), so the CLI's k-means needs no Torch.
dc3dcd_area(cluster DEPS dc3dcd_common dc3dcd_compute dc3dcd_blas OpenMP::OpenMP_CXX)
dc3dcd_area(baselines DEPS dc3dcd_geometry dc3dcd_compute ${CMAKE_DL_LIBS})
# The random forest's trees come from OpenCV's cv::ml::RTrees (libopencv-ml-dev, optional), built
# as the module dc3dcd-forest.so that baselines/random_forest.cpp loads on first use: linked into
# the executable, OpenCV's core would cost every command its start-up (baselines/random_forest.h).
option(DC3DCD_BUILD_FOREST "The random forest baseline (needs libopencv-ml-dev; OFF: --method rf refused)" ON)
if(DC3DCD_BUILD_FOREST)
  find_path(DC3DCD_OPENCV_INCLUDE_DIR opencv2/ml.hpp PATH_SUFFIXES opencv4)
  find_library(DC3DCD_OPENCV_ML_LIBRARY opencv_ml)
  find_library(DC3DCD_OPENCV_CORE_LIBRARY opencv_core)
  find_package(ZLIB QUIET)
endif()
if(DC3DCD_BUILD_FOREST AND DC3DCD_OPENCV_INCLUDE_DIR AND DC3DCD_OPENCV_ML_LIBRARY AND DC3DCD_OPENCV_CORE_LIBRARY AND ZLIB_FOUND)
  add_library(dc3dcd-forest MODULE baselines/rtrees/rtrees_forest.cpp)
  target_include_directories(dc3dcd-forest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${DC3DCD_OPENCV_INCLUDE_DIR})
  target_compile_options(dc3dcd-forest PRIVATE -Wall -Wextra -Wno-unused-parameter -fvisibility=hidden)
  target_link_libraries(dc3dcd-forest PRIVATE ${DC3DCD_OPENCV_ML_LIBRARY} ${DC3DCD_OPENCV_CORE_LIBRARY} ZLIB::ZLIB Threads::Threads)
  set_target_properties(dc3dcd-forest PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/dc3dcd)
  add_dependencies(dc3dcd_baselines dc3dcd-forest)  # whatever links the baselines finds its forest
  install(TARGETS dc3dcd-forest LIBRARY DESTINATION lib/dc3dcd COMPONENT cli)
  message(STATUS "OpenCV ml: random forest baseline (dc3dcd-forest.so)")
else()
  message(STATUS "No random forest baseline (DC3DCD_BUILD_FOREST off, or libopencv-ml-dev not found): --method rf refused")
endif()
# DSM rasters (highest point per cell) and their GeoTIFF / PNG output. GDAL (libgdal-dev, optional)
# lives in the module dc3dcd-gdal.so that raster/geotiff.cpp loads on first use, as the forest's
# OpenCV: linked into the executable it would load ~100 libraries into every command's start-up.
dc3dcd_area(raster DEPS dc3dcd_geometry ${CMAKE_DL_LIBS})
option(DC3DCD_BUILD_GDAL "GeoTIFF output (needs libgdal-dev; OFF: dc3dcd dsm writes its PNG previews only)" ON)
if(DC3DCD_BUILD_GDAL)
  find_package(GDAL QUIET)
endif()
if(DC3DCD_BUILD_GDAL AND GDAL_FOUND)
  add_library(dc3dcd-gdal MODULE raster/gdal/gdal_geotiff.cpp)
  target_include_directories(dc3dcd-gdal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(dc3dcd-gdal PRIVATE -Wall -Wextra -Wno-unused-parameter -fvisibility=hidden)
  target_link_libraries(dc3dcd-gdal PRIVATE GDAL::GDAL)
  set_target_properties(dc3dcd-gdal PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/dc3dcd)
  add_dependencies(dc3dcd_raster dc3dcd-gdal)
  install(TARGETS dc3dcd-gdal LIBRARY DESTINATION lib/dc3dcd COMPONENT cli)
  message(STATUS "GDAL ${GDAL_VERSION}: GeoTIFF output (dc3dcd-gdal.so)")
else()
  message(STATUS "No GDAL (DC3DCD_BUILD_GDAL off, or libgdal-dev not found): dc3dcd dsm writes no GeoTIFF")
endif()
dc3dcd_area(data DEPS dc3dcd_geometry dc3dcd_features)
# The analyst's review session (observable model, mapping, undo stack) and per-cluster statistics.
dc3dcd_area(review DEPS dc3dcd_features dc3dcd_eval dc3dcd_cluster dc3dcd_registration nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
# Epoch registration (vertical shift; rigid ICP / GICP and outlier removal with PCL) and coverage.
# PCL is optional (a GPU build with a pip LibTorch has none); its headers stay in rigid_icp.cpp.
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search registration filters)
dc3dcd_area(registration DEPS dc3dcd_geometry nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
if(PCL_FOUND)
  set_source_files_properties(registration/rigid_icp.cpp PROPERTIES
    INCLUDE_DIRECTORIES "${PCL_COMMON_INCLUDE_DIR}" COMPILE_OPTIONS -Wno-array-bounds)
  target_compile_definitions(dc3dcd_registration PRIVATE DC3DCD_HAVE_PCL=1)
  # The library files, not PCL_LIBRARIES: that one brings VTK and Qt, and PCL's targets put
  # /usr/include among the system include directories (breaking <cmath>'s include_next).
  foreach(c common kdtree search octree sample_consensus features registration filters)
    string(TOUPPER ${c} C)
    target_link_libraries(dc3dcd_registration PUBLIC ${PCL_${C}_LIBRARY})
  endforeach()
endif()
# Command-level jobs shared by the CLI and the studio (read inputs, run a step, write outputs)
# that need no network: epoch files, run records, the k-means baseline, simulation, change maps.
dc3dcd_area(workflow DEPS dc3dcd_io dc3dcd_sim dc3dcd_features dc3dcd_eval dc3dcd_cluster dc3dcd_raster dc3dcd_baselines
  dc3dcd_review dc3dcd_registration nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

# --- the network side (LibTorch): what `dc3dcd` loads from its network module on first use ------
# Position-independent: these archives also go into that shared module.
dc3dcd_area(nn TORCH PIC DEPS dc3dcd_data dc3dcd_compute nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
# Whole-cloud inference over grid cylinders (prediction, and the trainer's feature passes).
dc3dcd_area(predict PIC DEPS dc3dcd_data dc3dcd_nn)
# The DC3DCD deep-clustering trainer and its checkpoints.
dc3dcd_area(train TORCH PIC DEPS dc3dcd_predict dc3dcd_cluster dc3dcd_eval dc3dcd_nn dc3dcd_compute nlohmann_json::nlohmann_json)
# The DC3DCD jobs (train, predict, run) shared by the CLI's network module and the studio.
dc3dcd_area(dl_workflow TORCH PIC DEPS dc3dcd_workflow dc3dcd_baselines dc3dcd_data dc3dcd_nn dc3dcd_predict
  dc3dcd_train dc3dcd_review nlohmann_json::nlohmann_json)

# The areas without Torch (what the `dc3dcd` executable holds whole) and those with it.
set(DC3DCD_LIGHT_AREAS dc3dcd_common dc3dcd_compute dc3dcd_cloud dc3dcd_io dc3dcd_sim dc3dcd_geometry
  dc3dcd_features dc3dcd_eval dc3dcd_cluster dc3dcd_baselines dc3dcd_raster dc3dcd_data dc3dcd_review dc3dcd_registration
  dc3dcd_workflow PARENT_SCOPE)
set(DC3DCD_NETWORK_AREAS dc3dcd_dl_workflow dc3dcd_train dc3dcd_predict dc3dcd_nn PARENT_SCOPE)

add_library(dc3dcd_core INTERFACE)
target_link_libraries(dc3dcd_core INTERFACE dc3dcd_common dc3dcd_compute dc3dcd_cloud dc3dcd_io dc3dcd_sim
  dc3dcd_geometry dc3dcd_features dc3dcd_eval dc3dcd_cluster dc3dcd_baselines dc3dcd_raster dc3dcd_data dc3dcd_nn
  dc3dcd_predict dc3dcd_train dc3dcd_review dc3dcd_registration dc3dcd_workflow dc3dcd_dl_workflow)
target_compile_definitions(dc3dcd_core INTERFACE DC3DCD_VERSION="${PROJECT_VERSION}")

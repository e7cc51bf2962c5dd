cmake_minimum_required(VERSION 3.18)
# C is needed: VTK's CMake config pulls in MPI::MPI_C.
project(dc3dcd VERSION 0.1.0 DESCRIPTION "Unsupervised multiclass 3D change detection (DC3DCD)"
        LANGUAGES C CXX)

option(DC3DCD_BUILD_UI "Build the Qt/VTK studio (needs Qt5, VTK 9, PCL)" ON)
option(DC3DCD_BUILD_TESTS "Build the tests" ON)
option(DC3DCD_BUILD_BENCH "Build the benchmarks (label bench)" OFF)
set(DC3DCD_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined")
option(DC3DCD_BUILD_FUZZ "Build the libFuzzer targets tests/fuzz (clang; instruments the engine)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
if(DC3DCD_SANITIZE)
  add_compile_options(-fsanitize=${DC3DCD_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${DC3DCD_SANITIZE})
endif()
if(DC3DCD_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DC3DCD_BUILD_FUZZ needs clang (libFuzzer): CC=clang-14 CXX=clang++-14 cmake ...")
  endif()
  # UB stops the fuzzer and keeps the input (by default UBSan reports and carries on).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- engine dependencies (also present on a GPU machine with only a pip LibTorch) -------------
find_package(Torch REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(nanoflann QUIET)
find_package(nlohmann_json 3 QUIET)
find_package(CLI11 QUIET)
if(NOT nanoflann_FOUND OR NOT nlohmann_json_FOUND OR NOT CLI11_FOUND)
  message(FATAL_ERROR "nanoflann, nlohmann-json and CLI11 are required: run packaging/install-deps.sh")
endif()

# --- UI dependencies ----------------------------------------------------------------------------
if(DC3DCD_BUILD_UI)
  find_package(MPI COMPONENTS C)  # before VTK, or its config fails on MPI::MPI_C
  find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Test Concurrent)
  find_package(VTK 9 REQUIRED COMPONENTS GUISupportQt RenderingOpenGL2 RenderingCore
               InteractionStyle CommonCore IOImage RenderingAnnotation RenderingFreeType
               ChartsCore ViewsContext2D RenderingContext2D RenderingContextOpenGL2)
endif()

set(DC3DCD_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "The project's shared/ folder (paper, design, test data)")

add_subdirectory(core)
add_subdirectory(app)
if(DC3DCD_BUILD_UI)
  add_subdirectory(ui)
endif()
if(DC3DCD_BUILD_TESTS OR DC3DCD_BUILD_BENCH)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DC3DCD_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# The .deb, the desktop entry and the install rules of the resources (packaging/cpack.cmake).
include(packaging/cpack.cmake)

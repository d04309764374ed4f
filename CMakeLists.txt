cmake_minimum_required(VERSION 3.18)
project(turbojav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Release builds at -O2 rather than CMake's -O3 (this flag comes after it on the command line):
# 22 % less compile CPU on the largest unity batch (94.7 s -> 73.9 s), the same results bit for
# bit (no -ffast-math; no FMA on baseline x86-64). Empty keeps CMake's flags.
set(TURBOJAV_RELEASE_OPT "-O2" CACHE STRING "Optimisation flag of Release builds (empty: CMake's)")
if(TURBOJAV_RELEASE_OPT)
  add_compile_options("$<$<CONFIG:Release>:${TURBOJAV_RELEASE_OPT}>")
endif()

option(TURBOJAV_BUILD_TESTS "Build the Catch2 tests" ON)
option(TURBOJAV_BUILD_PYTHON "Build the turbojav_core Python module" ON)
option(TURBOJAV_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(TURBOJAV_WITH_TRACKER "Build the OpenCV tracker (jav_track)" ON)
option(TURBOJAV_INIT_NAN "Initialise Eigen matrices with NaN (debugging)" OFF)
set(TURBOJAV_SANITIZERS "" CACHE STRING "Sanitizers, e.g. address;undefined")
# Checks left out of TURBOJAV_SANITIZERS, e.g. vptr;alignment;null;pointer-overflow (the ones
# instrumenting every dereference: together a third of the -O0 sanitizer build's compile time).
set(TURBOJAV_SANITIZERS_OMIT "" CACHE STRING "Sanitizer checks to leave out, e.g. vptr;null")

if(TURBOJAV_SANITIZERS)
  string(REPLACE ";" "," _san "${TURBOJAV_SANITIZERS}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  if(TURBOJAV_SANITIZERS_OMIT)
    string(REPLACE ";" "," _san_omit "${TURBOJAV_SANITIZERS_OMIT}")
    add_compile_options(-fno-sanitize=${_san_omit})
  endif()
  add_link_options(-fsanitize=${_san})
endif()

find_package(Eigen3 CONFIG REQUIRED)
find_package(SUNDIALS CONFIG REQUIRED)
find_package(NLopt CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Header-only model.
add_library(turbojav_model INTERFACE)
add_library(turbojav::model ALIAS turbojav_model)
target_include_directories(turbojav_model INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(turbojav_model INTERFACE Eigen3::Eigen)
target_compile_features(turbojav_model INTERFACE cxx_std_17)
if(TURBOJAV_INIT_NAN)
  target_compile_definitions(turbojav_model INTERFACE EIGEN_INITIALIZE_MATRICES_BY_NAN)
endif()

add_subdirectory(src)
add_subdirectory(apps)
# cmake --install: headers, libraries, apps, data and the turbojav CMake package.
include(cmake/install.cmake)

if(TURBOJAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TURBOJAV_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bindings/CMakeLists.txt)
  add_subdirectory(bindings)
endif()
if(TURBOJAV_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  # Not part of `all`: benchmarks/run.sh builds the targets it runs, so the main job and the test
  # suite do not compile them (a fifth of a clean build's compile time).
  add_subdirectory(benchmarks EXCLUDE_FROM_ALL)
endif()

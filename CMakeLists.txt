cmake_minimum_required(VERSION 3.20)
project(mvemcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MVEMCAL_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(MVEMCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MVEMCAL_BUILD_BENCH "Build the Google Benchmark target 'bench'" ON)
option(MVEMCAL_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)
option(MVEMCAL_BUILD_PYTHON "Build the Python module (pybind11) where python3 is present" ON)

# Every dependency comes from Debian's packages (scripts/install-deps installs them).
find_package(Ceres 2.0 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(Boost 1.70 REQUIRED)  # headers only: Odeint
# fast-cpp-csv-parser (libfccp-dev) ships a header and no CMake config.
find_path(FCCP_INCLUDE_DIR libfccp/csv.h REQUIRED)
find_package(Threads REQUIRED)
# MATLAB .mat logs (libmatio-dev) through its pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
# zlib (zlib1g-dev, which libmatio-dev depends on): the level-5 reader inflates compressed
# variables itself.
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
# FMU archives (libzip-dev).
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# The Python module (pybind11-dev) for the python3 that has Debian's numpy and pytest: where
# python3 is present, pybind11 is required (scripts/install-deps installs it); where it is
# absent, the module is not built and the Python tests say they are skipped.
if(MVEMCAL_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    find_package(Python3 COMPONENTS Interpreter Development.Module
                 OPTIONAL_COMPONENTS Development.Embed)
    if(NOT Python3_Development.Module_FOUND)
      message(FATAL_ERROR "python3 is here but its headers are not: run ./scripts/install-deps "
                          "(python3-dev), or configure with -DMVEMCAL_BUILD_PYTHON=OFF")
    endif()
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.6 CONFIG)
    if(NOT pybind11_FOUND)
      message(FATAL_ERROR "python3 is here but pybind11 is not: run ./scripts/install-deps (or "
                          "configure with -DMVEMCAL_BUILD_PYTHON=OFF)")
    endif()
  endif()
endif()
# The FMU's shared library and the Python module link the model's static libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

add_library(mvemcal_warnings INTERFACE)
target_compile_options(mvemcal_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wconversion-null)
if(MVEMCAL_WARNINGS_AS_ERRORS)
  target_compile_options(mvemcal_warnings INTERFACE -Werror)
endif()

# The Jet-heavy units (the forms under the fits' Jets, the simulator's Jacobians, the bands):
# within their large evaluation functions GCC's default inlining limits leave Eigen's 8-wide
# Jet arithmetic as out-of-line calls, a third of `mvemcal run`'s time; larger limits inline
# it. Inlining changes no floating-point operation on x86-64 (no -ffast-math, and its baseline
# has no FMA to contract into), so the results there are bit for bit the same.
function(mvemcal_inline_jets)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} PROPERTIES
      COMPILE_OPTIONS "--param=large-function-growth=2000;--param=inline-unit-growth=2000;--param=max-inline-insns-single=2000")
  endif()
endfunction()

# Ceres' headers are third-party: keep their warnings out of ours.
get_target_property(_ceres_inc Ceres::ceres INTERFACE_INCLUDE_DIRECTORIES)

configure_file(src/model/common/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/mvemcal/version.h @ONLY)

add_subdirectory(src)
add_subdirectory(fitters)

if(MVEMCAL_BUILD_TESTS)
  add_subdirectory(examples)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(MVEMCAL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

if(MVEMCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()

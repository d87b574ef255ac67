cmake_minimum_required(VERSION 3.20)
project(Ordinate VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ORDINATE_BUILD_TESTS "Build the test suite" ON)
option(ORDINATE_BUILD_BENCHMARKS "Build ordinate-bench" ON)
option(ORDINATE_BUILD_PYTHON "Build the Python module (build/python/ordinate)" ON)
if(ORDINATE_SANITIZE)
  # A sanitized module would need the sanitizer runtime preloaded into Python.
  set(ORDINATE_BUILD_PYTHON OFF)
endif()
if(ORDINATE_BUILD_PYTHON)
  # The libraries go into the Python module, a shared object, as well as the programs.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(OpenMP REQUIRED)
find_package(glm REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(muparser REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # JSON written and read (solver/io/json_writer.hpp)
# Linear algebra and (with MPI) the decomposition: PETSc 3.18 from Debian, built on the
# same OpenMPI as ParaView's VTK. Only solver/linear includes PETSc's headers.
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
# VTK from ParaView's own packaging (paraview-dev): Debian's python3-paraview, which the
# real-ParaView test needs, conflicts with python3-vtk9 and hence with libvtk9-dev, so the
# project builds its writers against the VTK 9.2 that ParaView bundles. One coherent set.
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOImage RenderingFreeType
             PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/paraview-5.11/vtk NO_DEFAULT_PATH)

# The sweep runs one SIMD lane per ordinate (solver/core/sweep_kernel.hpp): a local build
# uses the host's full vector width; ORDINATE_PORTABLE=ON builds a binary for any x86-64.
option(ORDINATE_PORTABLE "Build for a generic CPU instead of the host's vector width" OFF)
if(NOT ORDINATE_PORTABLE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native ORDINATE_HAS_MARCH_NATIVE)
  if(ORDINATE_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
  endif()
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer build (scripts/sanitize runs the unit and
# reliability tests in it, as CI does once per run).
option(ORDINATE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(ORDINATE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to Ordinate's own targets only.
add_library(ordinate_warnings INTERFACE)
# -Wno-restrict: GCC 12 reports a false positive inside std::string's operator+.
target_compile_options(ordinate_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion -Wno-restrict)

add_subdirectory(mesh)
add_subdirectory(quadrature)
add_subdirectory(solver)

if(ORDINATE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # Formatting is part of the suite: a source that differs from .clang-format fails it.
  add_test(NAME clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
  set_tests_properties(clang_format PROPERTIES LABELS lint)
  # The folders' layers: an include upward (a cycle of folders) fails it.
  add_test(NAME folder_layers COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check-layers)
  set_tests_properties(folder_layers PROPERTIES LABELS lint)
endif()

if(ORDINATE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(ordinate-bench tests/bench/grind_time.cpp)
  target_link_libraries(ordinate-bench PRIVATE ordinate_io ordinate_process_allocator benchmark::benchmark
                        ordinate_warnings)
  target_compile_definitions(ordinate-bench PRIVATE ORDINATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(ordinate-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()

cmake_minimum_required(VERSION 3.20)
project(tridem VERSION 0.1.0 DESCRIPTION "DEM with triangle-mesh particles" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(TRIDEM_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(TRIDEM_TOP_LEVEL ON)
endif()

option(TRIDEM_BUILD_TESTS "Build the tests" ${TRIDEM_TOP_LEVEL})
option(TRIDEM_BUILD_BENCH "Build the benchmarks" ${TRIDEM_TOP_LEVEL})
option(TRIDEM_BUILD_APPS "Build the tridem command-line tool" ${TRIDEM_TOP_LEVEL})
option(TRIDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TRIDEM_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
set(TRIDEM_SIMD "none" CACHE STRING "SIMD level: none (portable x86-64), avx2, avx512, native")
set_property(CACHE TRIDEM_SIMD PROPERTY STRINGS none avx2 avx512 native)

include(cmake/tridem_options.cmake)

find_package(Qhull CONFIG REQUIRED)
find_package(Eigen3 3.3 CONFIG REQUIRED NO_MODULE)

configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/tridem/version.hpp @ONLY)

# --- Layers: one target per folder, dependencies one way (STYLE §1) -------------------------
# core + math: header-only.
add_library(tridem_math INTERFACE)
target_include_directories(tridem_math INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(tridem_math INTERFACE cxx_std_20)

# geometry: meshes, validation, mass properties, closest points, generators.
add_library(tridem_geometry STATIC
  src/geometry/triangle_mesh.cpp
  src/geometry/mesh_validation.cpp
  src/geometry/mass_properties.cpp
  src/geometry/closest_points.cpp
  src/geometry/convex_separation.cpp
  src/geometry/granulate.cpp
  src/geometry/primitives.cpp
  src/geometry/triangle_batch.cpp
  src/geometry/triangle_batch_scalar.cpp)
target_link_libraries(tridem_geometry PUBLIC tridem_math PRIVATE Qhull::qhull_r $<BUILD_INTERFACE:Eigen3::Eigen>)
tridem_set_warnings(tridem_geometry)
# The batched triangle kernel once per instruction set, chosen at run time (triangle_batch.cpp).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(tridem_geometry PRIVATE src/geometry/triangle_batch_avx2.cpp
                                         src/geometry/triangle_batch_avx512.cpp)
  set_source_files_properties(src/geometry/triangle_batch_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/geometry/triangle_batch_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512vl;-mavx2;-mfma")
  set_source_files_properties(src/geometry/triangle_batch.cpp PROPERTIES
                              COMPILE_DEFINITIONS TRIDEM_KERNEL_X86)
endif()

# io: mesh files.
add_library(tridem_io STATIC
  src/io/stl.cpp
  src/io/obj.cpp
  src/io/mesh_io.cpp
  src/io/atomic_file.cpp)
target_link_libraries(tridem_io PUBLIC tridem_geometry)
tridem_set_warnings(tridem_io)

# collision: broad phase (multilevel grid with a skin) and per-mesh bounding-volume trees.
add_library(tridem_collision STATIC
  src/collision/bvh.cpp
  src/collision/broad_phase.cpp
  src/collision/narrow_phase.cpp)
find_package(OpenMP REQUIRED)
target_link_libraries(tridem_collision PUBLIC tridem_geometry PRIVATE OpenMP::OpenMP_CXX)
tridem_set_warnings(tridem_collision)

# contact: materials, their pair table and the force law (normal, tangential, rolling).
add_library(tridem_contact STATIC
  src/contact/material.cpp
  src/contact/contact_law.cpp)
target_link_libraries(tridem_contact PUBLIC tridem_math)
tridem_set_warnings(tridem_contact)

# dynamics: rigid-body state and its time integration.
add_library(tridem_dynamics STATIC
  src/dynamics/integrator.cpp)
target_link_libraries(tridem_dynamics PUBLIC tridem_math)
tridem_set_warnings(tridem_dynamics)

# world: bodies, materials, contacts and the time step (threads over its stages).
find_package(fmt CONFIG REQUIRED)
add_library(tridem_world STATIC
  src/world/world.cpp)
target_link_libraries(tridem_world PUBLIC tridem_collision tridem_contact tridem_dynamics
                                   PRIVATE OpenMP::OpenMP_CXX fmt::fmt)
tridem_set_warnings(tridem_world)

# output: VTK XML snapshots with a .pvd series, CSV traces, PNG pictures (Cairo, headless).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(tridem_output STATIC
  src/output/vtk_writer.cpp
  src/output/png_renderer.cpp
  src/output/figures.cpp)
target_link_libraries(tridem_output PUBLIC tridem_math PRIVATE tridem_io PkgConfig::CAIRO)
tridem_set_warnings(tridem_output)

# scene: scenario files (TOML) and the particle generators that fill a world from them.
find_package(tomlplusplus CONFIG REQUIRED)
add_library(tridem_scene STATIC
  src/scene/scenario.cpp
  src/scene/build_world.cpp
  src/scene/hopper_metrics.cpp)
target_link_libraries(tridem_scene PUBLIC tridem_world PRIVATE tridem_io
                                   tomlplusplus::tomlplusplus fmt::fmt)
tridem_set_warnings(tridem_scene)

# The whole library.
add_library(tridem INTERFACE)
target_link_libraries(tridem INTERFACE tridem_math tridem_geometry tridem_io tridem_collision
                                       tridem_contact tridem_dynamics tridem_world tridem_output
                                       tridem_scene)
add_library(tridem::tridem ALIAS tridem)
# The headers hold inline arithmetic (Vec3, sphere_sphere, ...) that must round as the library's
# own code does (SPEC §5): code using tridem compiles it without contracted multiply-adds too,
# or a caller's inline copy could differ from the library's, and the linker may keep either.
target_compile_options(tridem INTERFACE -ffp-contract=off)
# Libraries built with the sanitizers need their runtimes in whatever links them, inside this
# project (add_link_options) and outside it (the installed tridem::tridem carries the option).
if(TRIDEM_SANITIZE)
  target_link_options(tridem INTERFACE -fsanitize=address,undefined)
endif()

if(TRIDEM_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(TRIDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRIDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TRIDEM_FUZZ)
  add_subdirectory(fuzz)
endif()

include(cmake/tridem_install.cmake)

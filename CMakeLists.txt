cmake_minimum_required(VERSION 3.25)
project(lmm VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Soft shadows from point lights with the Light Meshes Method")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # core is linked into loadable modules too
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(LMM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# ThreadSanitizer (the `tsan` preset): tests/ then builds lmm_tsan_tests, only
# the test files whose cases query modules and run the fill stage from
# several threads (tests/CMakeLists.txt), so the build fits in CI.
option(LMM_SANITIZE_THREAD "Build with ThreadSanitizer (tests: lmm_tsan_tests only)" OFF)
option(LMM_BUILD_TESTS "Build the test suite" ON)
# libFuzzer targets for the scene and mesh loaders (tests/fuzz); needs clang.
# A fuzz build holds only lmm_core and the targets, all instrumented.
option(LMM_FUZZ "Build only lmm_core and the libFuzzer targets (clang, ASan + UBSan)" OFF)

# The machine's own vector instructions for our code (Embree picks its own at
# run time). -ffp-contract=off keeps multiply-adds unfused, so results are
# the same bits as a portable build. Measured on garden 1024² with an experiment
# build that skips the Embree call of the segment tests (so only our own code
# is timed): lightmesh.fill 0.19-0.24 s portable, 0.15-0.18 s native.
# Turn off to build binaries for other machines. The asan preset builds with
# it off, so CI runs both the vector (AVX-512) and the portable code paths.
option(LMM_NATIVE "Compile for the build machine's CPU (-march=native)" ON)
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)
if(LMM_NATIVE AND NOT LMM_FUZZ)
  add_compile_options(-march=native -ffp-contract=off)
endif()
if(LMM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(LMM_SANITIZE_THREAD)
  if(LMM_SANITIZE OR LMM_FUZZ)
    message(FATAL_ERROR "LMM_SANITIZE_THREAD cannot be combined with LMM_SANITIZE or LMM_FUZZ")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
  # TBB's headers then report spawns and joins to a thread checker; the
  # test binary's tests/tsan/tbb_tsan.cpp turns them into TSan's ordering.
  add_compile_definitions(TBB_USE_PROFILING_TOOLS=2)
endif()

find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(tinyexr REQUIRED)
find_package(assimp 5 REQUIRED)  # glTF 2.0 and other model files (core/mesh_assimp.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

if(LMM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(core)
  add_subdirectory(tests/fuzz)
  return()
endif()
# Install layout: bin/lmm and lib/lmm/modules are fixed (the host finds its
# modules at ../lib/lmm/modules from its own folder); the header and the CMake
# package follow GNUInstallDirs (cmake/lmm_package.cmake).
include(GNUInstallDirs)
add_subdirectory(core)
add_subdirectory(core/embree)  # the host's Embree ray kernel (not a module)
add_subdirectory(silhouette)  # CGAL silhouettes and shadow volumes (vk-shadowvolume)
add_subdirectory(backends)
add_subdirectory(pipeline)
add_subdirectory(tools)
add_subdirectory(scenes)
include(cmake/lmm_package.cmake)
if(LMM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The `reference` visibility module: a project of its own, built against the
# module contract only (lmm::module_api: the header; no lmm library, no Embree).
#
# Inside lmm (add_subdirectory from backends/) it links the tree's
# lmm::module_api and its .so goes to ${LMM_MODULE_OUTPUT_DIR}, where the host
# finds it. Copied anywhere else, it builds unchanged against an installed lmm
# (backends/README.md, "Build it out of tree"):
#   cmake --install <lmm-build> --prefix <prefix>
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build
#   -> build/lmm_module_reference.so
# tests/test_modules.cpp runs exactly this on a copy of this folder.
cmake_minimum_required(VERSION 3.20)
project(lmm_module_reference C)

# Not find_package when the target exists already: in lmm's tree (or in any
# project that found lmm before adding this folder) that one is used.
if(NOT TARGET lmm::module_api)
  # 1.4 = the module ABI this file is written for (its table has the options
  # and alias of 1.4); the package accepts 1.y, y >= 4, only
  # (lmmConfigVersion.cmake, SameMajorVersion).
  find_package(lmm 1.4 CONFIG)
  if(NOT lmm_FOUND)
    message(FATAL_ERROR
      "lmm's CMake package (lmmConfig.cmake, module ABI 1.4 or a later 1.x) was not found. "
      "Install lmm (cmake --install <lmm-build> --prefix <prefix>) and pass "
      "-DCMAKE_PREFIX_PATH=<prefix> (or -Dlmm_DIR=<folder holding lmmConfig.cmake>).")
  endif()
endif()

add_library(lmm_module_reference MODULE reference_module.c)
target_link_libraries(lmm_module_reference PRIVATE lmm::module_api)
set_target_properties(lmm_module_reference PROPERTIES
  PREFIX ""                    # lmm_module_reference.so, not liblmm_...
  OUTPUT_NAME lmm_module_reference
  C_STANDARD 11
  C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF
  C_VISIBILITY_PRESET hidden   # only lmm_module_entry_v1 is exported
  POSITION_INDEPENDENT_CODE ON)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(lmm_module_reference PRIVATE -Wall -Wextra)
endif()
if(UNIX AND NOT APPLE)
  target_link_libraries(lmm_module_reference PRIVATE m)  # sqrt
endif()

if(DEFINED LMM_MODULE_OUTPUT_DIR)
  set_target_properties(lmm_module_reference PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${LMM_MODULE_OUTPUT_DIR}")
endif()

# The host looks in <prefix>/lib/lmm/modules, next to <prefix>/bin/lmm.
install(TARGETS lmm_module_reference LIBRARY DESTINATION lib/lmm/modules)

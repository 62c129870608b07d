# The `reference` visibility module: a project of its own, built against the
# contract header only (no lmm library, no Embree).
#
# Standalone:   cmake -S backends/reference -B /tmp/refmod && cmake --build /tmp/refmod
#   -> /tmp/refmod/lmm_module_reference.so
# A copy outside the source tree finds an installed header in
# <prefix>/include/lmm/ (pass -DCMAKE_PREFIX_PATH=<prefix>) or takes
# -DLMM_INCLUDE_DIR=<folder holding lmm_module.h>.
# Inside lmm (add_subdirectory), the .so goes to ${LMM_MODULE_OUTPUT_DIR}.
cmake_minimum_required(VERSION 3.20)
project(lmm_module_reference C)

find_path(LMM_INCLUDE_DIR lmm_module.h
  HINTS "${CMAKE_CURRENT_LIST_DIR}/.."
  PATH_SUFFIXES lmm
  DOC "Folder holding lmm_module.h (the source tree's backends/, or <prefix>/include/lmm)")
if(NOT LMM_INCLUDE_DIR OR NOT EXISTS "${LMM_INCLUDE_DIR}/lmm_module.h")
  message(FATAL_ERROR
    "lmm_module.h not found (LMM_INCLUDE_DIR=${LMM_INCLUDE_DIR}). Pass "
    "-DLMM_INCLUDE_DIR=<folder holding lmm_module.h>, e.g. <prefix>/include/lmm "
    "of an lmm installation or backends/ of its source tree, or "
    "-DCMAKE_PREFIX_PATH=<prefix>.")
endif()

add_library(lmm_module_reference MODULE reference_module.c)
target_include_directories(lmm_module_reference PRIVATE "${LMM_INCLUDE_DIR}")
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

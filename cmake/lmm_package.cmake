# Installs lmm's CMake package (lmmConfig.cmake, lmmConfigVersion.cmake,
# lmmTargets.cmake) so that a module copied out of the tree builds with
# find_package(lmm) against an installed prefix (backends/README.md).
# The target it exports, lmm::module_api, is defined in backends/.
include(CMakePackageConfigHelpers)

# The package's version is the module ABI's, read from the header so that the
# two cannot drift apart: SameMajorVersion then means "same ABI major", the
# rule the host applies when it loads a module (pipeline/module_registry.cpp).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
                                      ${PROJECT_SOURCE_DIR}/backends/lmm_module.h)
file(STRINGS ${PROJECT_SOURCE_DIR}/backends/lmm_module.h _lmm_abi_lines
     REGEX "^#define LMM_MODULE_ABI_(VERSION|MINOR) ")
string(REGEX MATCH "LMM_MODULE_ABI_VERSION ([0-9]+)" _ "${_lmm_abi_lines}")
set(LMM_MODULE_ABI_VERSION ${CMAKE_MATCH_1})
string(REGEX MATCH "LMM_MODULE_ABI_MINOR ([0-9]+)" _ "${_lmm_abi_lines}")
set(LMM_MODULE_ABI_MINOR ${CMAKE_MATCH_1})
if(NOT LMM_MODULE_ABI_VERSION OR LMM_MODULE_ABI_MINOR STREQUAL "")
  message(FATAL_ERROR "cannot read LMM_MODULE_ABI_VERSION / LMM_MODULE_ABI_MINOR from "
                      "backends/lmm_module.h (got '${_lmm_abi_lines}')")
endif()

set(LMM_CMAKE_PACKAGE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/lmm)
install(EXPORT lmmTargets NAMESPACE lmm:: DESTINATION ${LMM_CMAKE_PACKAGE_DIR}
        COMPONENT sdk)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/lmmConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/lmmConfig.cmake
  INSTALL_DESTINATION ${LMM_CMAKE_PACKAGE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/lmmConfigVersion.cmake
  VERSION ${LMM_MODULE_ABI_VERSION}.${LMM_MODULE_ABI_MINOR}
  COMPATIBILITY SameMajorVersion
  ARCH_INDEPENDENT)  # a header only: any architecture's module may use it
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lmmConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/lmmConfigVersion.cmake
        DESTINATION ${LMM_CMAKE_PACKAGE_DIR} COMPONENT sdk)

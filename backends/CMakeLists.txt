# backends: the module contract (lmm_module.h) and one folder per module.
# Modules are loadable shared libraries placed in <build>/lib/lmm/modules,
# the same layout as an installation (<prefix>/lib/lmm/modules).
set(LMM_MODULE_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib/lmm/modules)

# The modules that trace exact rays link the host's kernel (core/embree).
# The contract as a target: all a module needs from lmm. Exported as
# lmm::module_api in the installed package (cmake/lmm_package.cmake), and
# aliased here so that reference/ links the same name in the tree and out.
add_library(lmm_module_api INTERFACE)
add_library(lmm::module_api ALIAS lmm_module_api)
set_target_properties(lmm_module_api PROPERTIES EXPORT_NAME module_api)
target_include_directories(lmm_module_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/lmm>)
install(TARGETS lmm_module_api EXPORT lmmTargets COMPONENT sdk)
install(FILES lmm_module.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/lmm COMPONENT sdk)

add_subdirectory(embree)
add_subdirectory(gl_shadowmap)
add_subdirectory(vk_shadowvolume)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reference/CMakeLists.txt)
  add_subdirectory(reference)
endif()

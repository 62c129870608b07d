# The `gl-shadowmap` module (LMM-SM): headless EGL + OpenGL 4.5 core through
# libepoxy; a loadable library found by the host in lib/lmm/modules. Built only
# when libepoxy is found (its probe then says at run time whether GL works).
pkg_check_modules(EPOXY IMPORTED_TARGET epoxy)
if(NOT EPOXY_FOUND)
  message(STATUS "libepoxy not found: the gl-shadowmap module is not built")
  return()
endif()
add_library(lmm_module_gl_shadowmap MODULE
  gl_shadowmap_module.cpp egl_context.cpp gl_program.cpp gl_scene.cpp shadow_maps.cpp
  visibility_buffer.cpp)
target_include_directories(lmm_module_gl_shadowmap PRIVATE ${CMAKE_SOURCE_DIR})
# lmm_embree_kernel: the exact rays for nodes beside a shadow edge (edge_rays=1).
target_link_libraries(lmm_module_gl_shadowmap PRIVATE PkgConfig::EPOXY glm::glm
  nlohmann_json::nlohmann_json lmm_embree_kernel ${CMAKE_DL_LIBS})
set_target_properties(lmm_module_gl_shadowmap PROPERTIES
  PREFIX ""
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${LMM_MODULE_OUTPUT_DIR})
install(TARGETS lmm_module_gl_shadowmap LIBRARY DESTINATION lib/lmm/modules)

# Benchmark: embree against gl-shadowmap for the same nodes (docs/lmm-sm.md).
# Placed in bin/ so that the module registry finds ../lib/lmm/modules.
add_executable(lmm_bench_sm bench_lmm_sm.cpp)
target_link_libraries(lmm_bench_sm PRIVATE lmm_pipeline lmm_core)
set_target_properties(lmm_bench_sm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_dependencies(lmm_bench_sm lmm_module_embree lmm_module_gl_shadowmap)

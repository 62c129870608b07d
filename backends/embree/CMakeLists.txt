# The `embree` visibility module: a loadable library, found by the host in
# lib/lmm/modules.
add_library(lmm_module_embree MODULE embree_module.cpp)
target_link_libraries(lmm_module_embree PRIVATE lmm_embree_kernel)
set_target_properties(lmm_module_embree PROPERTIES
  PREFIX ""
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${LMM_MODULE_OUTPUT_DIR})
install(TARGETS lmm_module_embree LIBRARY DESTINATION lib/lmm/modules)

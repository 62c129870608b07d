# backends: the module contract (lmm_module.h) and one folder per module.
# Modules are loadable shared libraries placed in <build>/lib/lmm/modules,
# the same layout as an installation (<prefix>/lib/lmm/modules).
set(LMM_MODULE_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib/lmm/modules)

# Embree ray kernels, used in-process by the host (camera.depth, shade) and
# by the embree module.
add_library(lmm_embree_kernel STATIC embree/embree_kernel.cpp)
target_include_directories(lmm_embree_kernel PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lmm_embree_kernel PUBLIC embree glm::glm fmt::fmt)

add_subdirectory(embree)
add_subdirectory(gl_shadowmap)
add_subdirectory(vk_shadowvolume)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reference/CMakeLists.txt)
  add_subdirectory(reference)
endif()
install(FILES lmm_module.h DESTINATION include/lmm)

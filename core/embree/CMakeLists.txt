# The host's Embree ray kernel (embree_kernel.h): one BVH over the scene,
# robust closest-hit and occlusion queries in 16-wide packets, kt products
# through transparent objects. Used in-process by the pipeline (camera.depth,
# shade, the bench) and linked into the modules that trace exact rays (embree,
# gl-shadowmap's edge rays). Not a module itself: backends/ holds only those.
add_library(lmm_embree_kernel STATIC embree_kernel.cpp node_rays.cpp)
target_include_directories(lmm_embree_kernel PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lmm_embree_kernel PUBLIC embree glm::glm fmt::fmt)

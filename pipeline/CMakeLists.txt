# pipeline: the stages camera.depth, lightmesh.fill, shade and aa; the lmm, penumbra and area
# methods; the module registry; the render driver.
file(GLOB LMM_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(lmm_pipeline STATIC ${LMM_PIPELINE_SOURCES})
target_link_libraries(lmm_pipeline PUBLIC lmm_core lmm_embree_kernel TBB::tbb ${CMAKE_DL_LIBS})
# sqrt as a vector instruction (errno is never read).
set_source_files_properties(local_terms.cpp area_light.cpp penumbra.cpp penumbra_ball.cpp penumbra_lanes.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)

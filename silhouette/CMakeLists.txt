# lmm_silhouette: silhouette edges and capped shadow volumes (see README.md).
# CGAL 5.5 is header-only; its exact predicates need gmp/mpfr, which
# CGAL::CGAL brings in. Position-independent: linked into the
# vk-shadowvolume loadable module.
find_package(CGAL REQUIRED)
add_library(lmm_silhouette STATIC topology.cpp volume.cpp)
target_include_directories(lmm_silhouette PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lmm_silhouette PRIVATE CGAL::CGAL TBB::tbb)
set_target_properties(lmm_silhouette PROPERTIES POSITION_INDEPENDENT_CODE ON)

# core: math, scene model and loading, mesh and model files (Assimp), images, metrics.
# No GPU, no CGAL.
file(GLOB LMM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(lmm_core STATIC ${LMM_CORE_SOURCES})
target_include_directories(lmm_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lmm_core
  PUBLIC glm::glm fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE assimp::assimp tinyobjloader::tinyobjloader tinyexr::tinyexr PkgConfig::STB)

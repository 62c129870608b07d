find_package(Catch2 2 REQUIRED)
include(Catch)
file(GLOB LMM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(lmm_tests ${LMM_TEST_SOURCES})
target_link_libraries(lmm_tests PRIVATE lmm_pipeline lmm_core Catch2::Catch2 tinyexr::tinyexr PkgConfig::STB)
target_compile_definitions(lmm_tests PRIVATE
  LMM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  LMM_BINARY="$<TARGET_FILE:lmm>"
  LMM_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")
add_dependencies(lmm_tests lmm scenes)
catch_discover_tests(lmm_tests WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

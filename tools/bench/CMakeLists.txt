# `lmm bench` (README.md in this folder says what it measures): a static
# library linked into the lmm program.
file(GLOB LMM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(lmm_bench STATIC ${LMM_BENCH_SOURCES})
target_link_libraries(lmm_bench PUBLIC lmm_pipeline lmm_core CLI11::CLI11)
# Where `lmm bench` looks for gazebo/park/garden when neither --scenes-dir nor
# ./scenes has them: the source tree, where the build generates them.
target_compile_definitions(lmm_bench PRIVATE LMM_DEFAULT_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")

add_subdirectory(bench)

add_executable(lmm lmm_main.cpp)
# bin/ beside lib/lmm/modules: the layout the module registry expects, as installed.
set_target_properties(lmm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS lmm RUNTIME DESTINATION bin)
target_link_libraries(lmm PRIVATE lmm_bench lmm_pipeline lmm_core CLI11::CLI11)

# Deterministic generator of the benchmark scenes (gazebo, park, garden).
add_executable(gen_scenes gen_scenes.cpp)
# Standard library only: it runs before anything else is built.

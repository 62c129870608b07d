add_executable(lmm lmm_main.cpp)
target_link_libraries(lmm PRIVATE lmm_pipeline lmm_core CLI11::CLI11)

# Deterministic generator of the benchmark scenes (gazebo, park, garden).
add_executable(gen_scenes gen_scenes.cpp)
target_link_libraries(gen_scenes PRIVATE lmm_core)

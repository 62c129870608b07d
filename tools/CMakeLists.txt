add_subdirectory(bench)

add_executable(lmm lmm_main.cpp)
# bin/ beside lib/lmm/modules: the layout the module registry expects, as installed.
set_target_properties(lmm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS lmm RUNTIME DESTINATION bin)
target_link_libraries(lmm PRIVATE lmm_bench lmm_pipeline lmm_core CLI11::CLI11)

# Deterministic generator of the benchmark scenes (gazebo, park, garden).
add_executable(gen_scenes gen_scenes.cpp)
# Standard library only: it runs before anything else is built.

# MPI (docs/mpi.md): under mpirun with more than one process, lmm render and
# lmm bench share their work; without MPI lmm is built and runs as alone.
option(LMM_MPI "Build lmm with MPI when it is found (mpirun -np N lmm render ...)" ON)
if(LMM_MPI)
  find_package(MPI COMPONENTS C)
endif()
target_sources(lmm PRIVATE mpi/announced.cpp)
# The scene check needs no MPI (pipeline/peers.h); lmm bench calls it too.
target_sources(lmm_bench PRIVATE mpi/same_scene.cpp)
if(LMM_MPI AND MPI_C_FOUND)
  target_sources(lmm PRIVATE mpi/mpi_peers.cpp)
  target_link_libraries(lmm PRIVATE MPI::MPI_C)
  set(LMM_HAVE_MPI ON PARENT_SCOPE)
  set(LMM_MPIEXEC "${MPIEXEC_EXECUTABLE}" PARENT_SCOPE)
  message(STATUS "lmm: MPI found (${MPIEXEC_EXECUTABLE}): mpirun -np N lmm render shares the work")
else()
  target_sources(lmm PRIVATE mpi/no_mpi.cpp)
  set(LMM_HAVE_MPI OFF PARENT_SCOPE)
  message(STATUS "lmm: no MPI: lmm runs in one process")
endif()

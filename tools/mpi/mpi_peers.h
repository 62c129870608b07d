// `lmm` under mpirun or srun (docs/mpi.md): with more than one process the
// subcommands render and bench share their work (pipeline/peers.h); alone,
// lmm never calls MPI. Built with MPI where CMake finds it (tools/CMakeLists.txt),
// else no_mpi.cpp stands in and lmm always runs alone.
#pragma once
#include <memory>

#include "core/scene.h"
#include "pipeline/peers.h"

namespace lmm {

// The job's processes when this process was started by an MPI launcher with
// more than one process (its environment says so: OMPI_COMM_WORLD_SIZE,
// PMI_SIZE, or PMIX_RANK with SLURM_NTASKS); MPI is initialised then and
// finalised when the object goes. Null otherwise, MPI untouched.
std::unique_ptr<Peers> start_peers(int* argc, char*** argv);

// The number of processes the environment announces (1 when none does):
// what start_peers goes by, for builds without MPI to refuse such a job.
int announced_processes();

// Collective: throws InputError (naming the file, rank and host) on a
// process whose loaded scene (file bytes and geometry) hashes differently
// from process 0's.
uint64_t scene_digest(const Scene& scene);
void check_same_scene(Peers& peers, const Scene& scene);

// Collective: throws InputError on every process when any process's render
// settings (`settings`: one "key=value" line each, in one order; the scene
// after the command line's overrides) differ from process 0's, naming the
// first that differs. Processes given different options rendered different
// grids or passes and crashed, hung or wrote a mixed image.
void check_same_settings(Peers& peers, const std::string& settings);

}  // namespace lmm

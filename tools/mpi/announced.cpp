// How many processes an MPI launcher started (tools/mpi/mpi_peers.h), read
// from the environment before MPI is touched: a plain run never initialises it.
#include <cstdlib>
#include <string>

#include "tools/mpi/mpi_peers.h"

namespace lmm {

int announced_processes() {
  auto number = [](const char* name) {
    const char* v = std::getenv(name);
    if (!v || !*v) return 0;
    try {
      return std::stoi(v);
    } catch (...) {
      return 0;
    }
  };
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
    if (const int n = number(name); n > 0) return n;
  if (std::getenv("PMIX_RANK"))
    if (const int n = number("SLURM_NTASKS"); n > 0) return n;
  return 1;
}

}  // namespace lmm

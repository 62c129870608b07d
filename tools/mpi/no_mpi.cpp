// start_peers for builds without MPI (tools/mpi/mpi_peers.h): lmm runs alone.
#include "tools/mpi/mpi_peers.h"

namespace lmm {

std::unique_ptr<Peers> start_peers(int*, char***) {
  return nullptr;
}

}  // namespace lmm

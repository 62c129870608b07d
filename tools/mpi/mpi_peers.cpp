// Peers over MPI (pipeline/peers.h, tools/mpi/mpi_peers.h). The deal is a
// counter on rank 0 in an MPI window, advanced by MPI_Fetch_and_op under a
// passive-target epoch: no process serves it, so a busy rank 0 delays no one
// (on one host OpenMPI's osc/sm does it in shared memory; across hosts the
// network's atomics, or OpenMPI's progress in rank 0's next MPI call).
// Byte strings travel by MPI_Allgatherv / MPI_Gatherv / MPI_Bcast, counted
// in int: more than 2 GiB from one process is refused (an image of 2^27
// pixels per process; split the job further).
#include <fmt/format.h>
#define OMPI_SKIP_MPICXX 1  // the C API alone (no C++ bindings to link)
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <stdexcept>

#include "tools/mpi/mpi_peers.h"

namespace lmm {

namespace {

class MpiPeers final : public Peers {
 public:
  MpiPeers(int* argc, char*** argv) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    char name[MPI_MAX_PROCESSOR_NAME] = {};
    int len = 0;
    MPI_Get_processor_name(name, &len);
    host_.assign(name, size_t(len));
    MPI_Win_allocate(rank_ == 0 ? MPI_Aint(sizeof(int64_t)) : 0, sizeof(int64_t), MPI_INFO_NULL,
                     MPI_COMM_WORLD, &counter_, &win_);
    if (rank_ == 0) *counter_ = 0;
    MPI_Win_lock_all(0, win_);
    MPI_Barrier(MPI_COMM_WORLD);
  }
  ~MpiPeers() override {
    MPI_Win_unlock_all(win_);
    MPI_Win_free(&win_);
    MPI_Finalize();
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  std::string host() const override { return host_; }

  void start_deal() override {
    MPI_Barrier(MPI_COMM_WORLD);
    if (rank_ == 0) {
      const int64_t zero = 0;
      MPI_Accumulate(&zero, 1, MPI_INT64_T, 0, 0, 1, MPI_INT64_T, MPI_REPLACE, win_);
      MPI_Win_flush(0, win_);
    }
    MPI_Barrier(MPI_COMM_WORLD);
  }

  bool next(int64_t total, int64_t chunk, int64_t* begin, int64_t* end) override {
    int64_t old = 0;
    MPI_Fetch_and_op(&chunk, &old, MPI_INT64_T, 0, 0, MPI_SUM, win_);
    MPI_Win_flush(0, win_);
    if (old >= total) return false;
    *begin = old, *end = std::min(total, old + chunk);
    return true;
  }

  std::vector<std::string> all_gather(const std::string& mine) override {
    const std::vector<int> counts = counts_of(mine, /*all=*/true);
    std::vector<int> displs;
    std::string buf(offsets(counts, displs), '\0');
    MPI_Allgatherv(mine.data(), int(mine.size()), MPI_BYTE, buf.data(), counts.data(),
                   displs.data(), MPI_BYTE, MPI_COMM_WORLD);
    return split(buf, counts, displs);
  }

  std::vector<std::string> gather(const std::string& mine) override {
    const std::vector<int> counts = counts_of(mine, /*all=*/false);
    std::vector<int> displs;
    std::string buf(rank_ == 0 ? offsets(counts, displs) : 0, '\0');
    MPI_Gatherv(mine.data(), int(mine.size()), MPI_BYTE, buf.data(), counts.data(), displs.data(),
                MPI_BYTE, 0, MPI_COMM_WORLD);
    if (rank_ != 0) return {};
    return split(buf, counts, displs);
  }

  std::string broadcast(const std::string& data) override {
    int64_t n = int64_t(data.size());
    MPI_Bcast(&n, 1, MPI_INT64_T, 0, MPI_COMM_WORLD);
    std::string out = rank_ == 0 ? data : std::string(size_t(n), '\0');
    MPI_Bcast(out.data(), int(n), MPI_BYTE, 0, MPI_COMM_WORLD);
    return out;
  }

  void barrier() override { MPI_Barrier(MPI_COMM_WORLD); }

  [[noreturn]] void abort_job(int code) override {
    std::fflush(stdout);
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    _exit(code);  // MPI_Abort does not return; this says so to the compiler
  }

 private:
  std::vector<int> counts_of(const std::string& mine, bool all) {
    if (mine.size() > size_t(INT_MAX))
      throw std::runtime_error(fmt::format(
          "rank {}: {} bytes to send in one message, more than MPI's int counts hold; use more "
          "processes or a smaller image",
          rank_, mine.size()));
    const int n = int(mine.size());
    std::vector<int> counts(size_t(size_), 0);
    if (all)
      MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    else
      MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    return counts;
  }
  size_t offsets(const std::vector<int>& counts, std::vector<int>& displs) const {
    displs.assign(counts.size(), 0);
    size_t total = 0;
    for (size_t r = 0; r < counts.size(); ++r) {
      if (total > size_t(INT_MAX))
        throw std::runtime_error("more than 2 GiB gathered in one message: use a smaller image");
      displs[r] = int(total);
      total += size_t(counts[r]);
    }
    return total;
  }
  static std::vector<std::string> split(const std::string& buf, const std::vector<int>& counts,
                                        const std::vector<int>& displs) {
    std::vector<std::string> out;
    for (size_t r = 0; r < counts.size(); ++r)
      out.emplace_back(buf.data() + displs[r], size_t(counts[r]));
    return out;
  }

  int rank_ = 0, size_ = 1;
  std::string host_;
  MPI_Win win_ = MPI_WIN_NULL;
  int64_t* counter_ = nullptr;
};

}  // namespace

std::unique_ptr<Peers> start_peers(int* argc, char*** argv) {
  if (announced_processes() <= 1) return nullptr;
  return std::make_unique<MpiPeers>(argc, argv);
}

}  // namespace lmm

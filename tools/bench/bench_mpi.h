// `lmm bench` on MPI ranks (docs/mpi.md, issue 21): `mpirun -np N lmm bench`
// deals the bench's cells to the ranks and rank 0 alone writes the report.
//
// A cell is one render of the matrix: one repetition of one row (scene x
// size x method x h x r/h; rt and area rows once per scene and size, lmm rows
// per h and r/h, each lmm row's equal-time area run), or one area reference
// that is not in the cache. Cells differ in cost by orders of magnitude (a
// 4096-sample reference against a 256² rt render), so they are dealt
// dynamically, one at a time, from the shared counter of pipeline/peers.h:
// the references first (the longest), then the rows in the report's order.
// Each cell is rendered by one rank alone with --threads threads (its
// timings are that rank's); the equal-time runs, whose sample counts come
// from the other rows' times, are a second deal after the first.
//
// Then rank 0 runs the one-process report loop (run.cpp's run_in_out) with
// `Renders` handing back the ranks' results in the loop's order, each
// fetched from its rank when the loop reaches it (so rank 0 holds one row's
// images at a time, as one process does): the comparisons, the leak, the
// pictures, the cache entries of the references the ranks rendered, and the
// CSV, Markdown, plot and HTML are rank 0's, made by the same code as alone,
// so the report is the one-process report but for the timings. Every other
// rank writes nothing. A rank that fails stops the job (lmm_main.cpp): no
// report is written, since rank 0 writes only after every cell is done.
#pragma once
#include <string>
#include <vector>

#include "tools/bench/bench.h"

namespace lmm::bench {

// Where run_in_out's renders come from when they were made elsewhere.
class Renders {
 public:
  virtual ~Renders() = default;
  // The next row of the loop (its arguments are checked against the row the
  // ranks rendered); `image` gets its first repetition's image.
  virtual Run run(Scene& scene, const std::string& scene_name, const Method& m, double h, double q,
                  const Options& o, Image& image) = 0;
  virtual Reference reference(const Scene& scene, const std::string& scene_name, int samples,
                              const Options& o) = 0;
  // The node disagreement of the row just handed back (method m at h, r/h).
  virtual NodeDisagreement nodes(const std::string& method, double h, double q) = 0;
  // Lines for the report's notes (which ranks ran the cells).
  virtual std::vector<std::string> notes() const = 0;
};

// run.cpp: where the scenes are (--scenes-dir, ./scenes or the source tree's); a row's Run
// with what names it (scene, size, method, h and r/h for lmm) and nothing measured; one row's
// renders (o.repeat of them) in this process; the area run of equal cost; the report loop,
// rendering itself when `from` is null.
std::filesystem::path scenes_dir(const Options& o);
Run named_run(const std::string& scene_name, int size, const Method& m, double h, double q);
Run render_run(Scene& scene, const std::string& scene_name, const Method& m, double h, double q,
               const Options& o, Image& image);
Method equal_time_method(const std::vector<Run>& area_rows, double seconds);
int run_in_out(const Options& o, Renders* from);

// bench_mpi.cpp: the bench of o.peers' job, called by run() on every rank.
int run_mpi(const Options& o);

}  // namespace lmm::bench

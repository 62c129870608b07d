// The paper's seconds (shared/paper.md §5: base LMM, LMM-SM, LMM-SV on their
// hardware, about 2012), keyed by our scene names.
#include <cmath>

#include "tools/bench/bench.h"

namespace lmm::bench {

const std::vector<PaperRow>& paper_rows() {
  static const std::vector<PaperRow> rows = {
      {"gazebo", 1024, 2.0, 2.1, 13.2, 11.0, 12.3}, {"gazebo", 1024, 2.0, 3.1, 20.5, 16.7, 18.0},
      {"gazebo", 1024, 1.0, 2.1, 18.4, 11.6, 19.8}, {"gazebo", 1024, 1.0, 3.1, 28.9, 17.7, 25.9},
      {"gazebo", 2048, 2.0, 2.1, 45.4, 41.9, 43.9}, {"gazebo", 2048, 2.0, 3.1, 69.9, 63.9, 65.5},
      {"gazebo", 2048, 1.0, 2.1, 51.1, 43.0, 51.6}, {"gazebo", 2048, 1.0, 3.1, 79.1, 66.1, 74.3},
      {"park", 1024, 2.0, 2.1, 27.0, 22.3, 24.0},   {"park", 1024, 2.0, 3.1, 34.0, 26.7, 28.4},
      {"park", 1024, 1.0, 2.1, 37.0, 23.0, 31.0},   {"park", 1024, 1.0, 3.1, 50.8, 28.0, 37.3},
      {"park", 2048, 2.0, 2.1, 90.6, 84.4, 96.6},   {"park", 2048, 2.0, 3.1, 109.6, 101.0, 102.3},
      {"park", 2048, 1.0, 2.1, 101.8, 87.0, 94.1},  {"park", 2048, 1.0, 3.1, 127.5, 103.5, 110.6},
      {"garden", 1024, 2.0, 2.1, 24.1, 15.3, 16.9}, {"garden", 1024, 2.0, 3.1, 31.4, 21.0, 22.3},
      {"garden", 1024, 1.0, 2.1, 37.2, 16.4, 21.3}, {"garden", 1024, 1.0, 3.1, 55.3, 22.8, 27.7},
      {"garden", 2048, 2.0, 2.1, 65.4, 56.2, 58.1}, {"garden", 2048, 2.0, 3.1, 89.0, 76.8, 77.9},
      {"garden", 2048, 1.0, 2.1, 81.4, 57.8, 63.2}, {"garden", 2048, 1.0, 3.1, 115.0, 79.2, 83.3},
  };
  return rows;
}

const PaperRow* paper_row(const std::string& scene, int size, double h, double r_over_h) {
  for (const PaperRow& p : paper_rows())
    if (scene == p.scene && size == p.size && std::fabs(h - p.h) < 1e-9 &&
        std::fabs(r_over_h - p.r_over_h) < 1e-9)
      return &p;
  return nullptr;
}

std::string paper_column(const std::string& module) {
  if (module == "embree") return "LMM";
  if (module == "gl-shadowmap") return "LMM-SM";
  if (module == "vk-shadowvolume") return "LMM-SV";
  return "";
}

}  // namespace lmm::bench

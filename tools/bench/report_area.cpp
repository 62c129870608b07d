// The report's tables against the area-light reference (bench.h):
//   1. every run's time and its error against the reference
//   2. equal time: each lmm row beside the area run of the same cost
#include <fmt/format.h>

#include <cmath>
#include <map>

#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

std::string psnr(const std::optional<ImageErrors>& e) {
  if (!e) return "—";
  return std::isinf(e->psnr) ? "∞" : fmt::format("{:.2f}", e->psnr);
}
std::string rmse(const std::optional<ImageErrors>& e) {
  return e ? fmt::format("{:.4g}", e->rmse) : "—";
}
std::string config(const Run& r, bool lmm) {
  return lmm ? fmt::format("{:g}", r.h) : "";
}

// "scene: radius, radius" from the scene's first area run.
std::string radii(const std::vector<Run>& runs) {
  std::map<std::string, std::string> by_scene;
  for (const Run& r : runs) {
    if (!r.samples || by_scene.count(r.scene) || !r.stats.extra.contains("area")) continue;
    std::string s;
    for (const auto& v : r.stats.extra["area"]["light_radius"])
      s += (s.empty() ? "" : ", ") + fmt::format("{:g}", v.get<double>());
    by_scene[r.scene] = s;
  }
  std::string out;
  for (const auto& [scene, s] : by_scene) out += (out.empty() ? "" : "; ") + scene + " " + s;
  return out;
}

}  // namespace

std::vector<Table> area_tables(const Report& rep) {
  std::vector<Table> out;
  std::map<std::pair<std::string, int>, const Run*> rt_row;
  for (const Run& r : rep.runs)
    if (r.method == "rt") rt_row[{r.scene, r.size}] = &r;

  Table a;
  a.title = "Against the area-light reference";
  a.caption = fmt::format(
      "Each point light as a sphere of its scene radius (light radii: {}), rendered by method "
      "area with {} samples per light and shading point: the soft shadows a light of that "
      "size casts. RMSE and PSNR against it, 0–1 scale of linear radiance; time = median of "
      "the sum of the render's stages; time / RT = the median over the repetitions of "
      "that time over RT's rendered just before it, the same scene and size (with "
      "--no-rt-beside: over the RT row's median). area:N = "
      "method area with N samples; rows marked \"equal time\" are sized to cost what the named "
      "lmm row costs (table below).",
      radii(rep.runs), rep.opt.reference_samples);
  a.header = {"scene",     "image",        "h",           "r/h", "method", "time (s)",
              "time / RT", "RMSE vs area", "PSNR vs area"};
  for (const Run& r : rep.runs) {
    const bool lmm = !r.module.empty();
    const double t = r.over_rt(rt_row[{r.scene, r.size}]);
    std::string method = r.method;
    if (!r.equal_time_of.empty()) method += " (equal time of " + r.equal_time_of + ")";
    a.rows.push_back({r.scene, fmt::format("{}²", r.size), config(r, lmm),
                      lmm ? fmt::format("{:g}", r.r_over_h) : "", method,
                      fmt::format("{:.3f}", r.median_total()),
                      t > 0 ? fmt::format("{:.2f}", t) : "—", rmse(r.vs_area), psnr(r.vs_area)});
  }
  out.push_back(a);

  Table e;
  e.title = "Equal time: LMM against sampling the light";
  e.caption =
      "For each lmm row, method area with the most samples N whose time, on the model a + "
      "p·⌈N/16⌉ + s·N (primary work, 16-wide shadow-ray packets, per-sample set-up) fitted to "
      "the area rows' times of the same scene and size, is at most the lmm row's; that area "
      "run was then rendered and timed in the same bench (its time is shown: the machine's "
      "speed varies between runs). Closer = the one with the smaller RMSE against the area "
      "reference.";
  e.header = {"scene",    "image",        "h",      "r/h",           "method",
              "time (s)", "RMSE vs area", "area N", "area time (s)", "area RMSE vs area",
              "closer"};
  for (const Run& r : rep.runs) {
    if (r.module.empty()) continue;
    const std::string of = fmt::format("{} h={:g} r/h={:g}", r.method, r.h, r.r_over_h);
    const Run* eq = nullptr;
    for (const Run& x : rep.runs)
      if (x.scene == r.scene && x.size == r.size && x.equal_time_of == of) eq = &x;
    if (!eq) continue;
    std::string closer = "—";
    if (r.vs_area && eq->vs_area) closer = r.vs_area->rmse < eq->vs_area->rmse ? "lmm" : "area";
    e.rows.push_back({r.scene, fmt::format("{}²", r.size), fmt::format("{:g}", r.h),
                      fmt::format("{:g}", r.r_over_h), r.method,
                      fmt::format("{:.3f}", r.median_total()), rmse(r.vs_area),
                      std::to_string(eq->samples), fmt::format("{:.3f}", eq->median_total()),
                      rmse(eq->vs_area), closer});
  }
  if (!e.rows.empty()) out.push_back(e);
  return out;
}

}  // namespace lmm::bench

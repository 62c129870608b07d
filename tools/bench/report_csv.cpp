// bench.csv: one row per run (a method at one scene, size, h, r/h), medians
// over the repetitions; every column is described in docs/benchmarks.md.
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/image.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:.6g}", v);
}
std::string stage(const Run& r, const char* name) {
  const double v = r.median_stage(name);
  return v < 0 ? "" : num(v);
}
uint64_t lm_u64(const Run& r, const char* key) {
  const auto& e = r.stats.extra;
  if (!e.contains("lightmesh") || !e["lightmesh"].contains(key)) return 0;
  const auto& v = e["lightmesh"][key];
  if (v.is_array()) {
    uint64_t s = 0;
    for (const auto& x : v) s += x.get<uint64_t>();
    return s;
  }
  return v.get<uint64_t>();
}

}  // namespace

const char* const kCsvHeader =
    "scene,size,h,r_over_h,method,module,repeats,total_s,total_min_s,total_max_s,render_s,"
    "bvh_build_s,lightmesh_setup_s,camera_depth_s,lightmesh_fill_s,shade_s,rays_primary,"
    "rays_shadow,rays_reflection,rays_refraction,segment_tests,nodes_touched,node_queries,"
    "lazy_nodes,lightmesh_bytes,mask_bytes,peak_rss_bytes,embree_rmse,embree_psnr,"
    "embree_max_abs,embree_frac_over_1_255,node_samples,node_differ,node_disagree,rt_rmse,"
    "rt_psnr,rt_max_abs,rt_frac_over_1_255,leak,leak_pixels,leak_domain,leak_3d,leak_3d_pixels,"
    "fill_embree_s,shade_embree_s,fill_ratio,shade_ratio,times_s,light_samples,rmse_vs_area,"
    "psnr_vs_area,equal_time_of,segment_tests_answered,rt_beside_s,over_rt_beside_ratio";

void write_csv(const Report& rep, const std::filesystem::path& file) {
  std::ostringstream out;
  out << kCsvHeader << "\n";
  for (const Run& r : rep.runs) {
    const bool lmm = !r.module.empty();
    std::vector<std::string> c = {r.scene,
                                  std::to_string(r.size),
                                  lmm ? num(r.h) : "",
                                  lmm ? num(r.r_over_h) : "",
                                  r.method,
                                  r.module,
                                  std::to_string(r.total_s.size()),
                                  num(r.median_total()),
                                  num(r.min_total()),
                                  num(r.max_total()),
                                  num(median(r.render_s)),
                                  stage(r, "bvh.build"),
                                  stage(r, "lightmesh.setup"),
                                  stage(r, "camera.depth"),
                                  stage(r, "lightmesh.fill"),
                                  stage(r, "shade"),
                                  std::to_string(r.stats.rays.primary),
                                  std::to_string(r.stats.rays.shadow),
                                  std::to_string(r.stats.rays.reflection),
                                  std::to_string(r.stats.rays.refraction)};
    for (const char* k :
         {"segment_tests", "nodes_touched", "node_rays", "lazy_nodes", "bytes", "mask_bytes"})
      c.push_back(lmm ? std::to_string(lm_u64(r, k)) : "");
    c.push_back(std::to_string(r.peak_rss));
    auto errs = [&](const std::optional<ImageErrors>& e) {
      for (double v :
           {e ? e->rmse : 0, e ? e->psnr : 0, e ? e->max_abs : 0, e ? e->frac_over_1_255 : 0})
        c.push_back(e ? num(v) : "");
    };
    errs(r.vs_embree);
    c.push_back(r.nodes ? std::to_string(r.nodes->samples) : "");
    c.push_back(r.nodes ? std::to_string(r.nodes->differ) : "");
    c.push_back(r.nodes ? num(r.nodes->share()) : "");
    errs(r.vs_rt);
    c.push_back(r.leak ? num(r.leak->share) : "");
    c.push_back(r.leak ? std::to_string(r.leak->pixels) : "");
    c.push_back(r.leak ? std::to_string(r.leak->domain) : "");
    c.push_back(r.leak_3d ? num(r.leak_3d->share) : "");
    c.push_back(r.leak_3d ? std::to_string(r.leak_3d->pixels) : "");
    for (const std::vector<double>* v :
         {&r.fill_embree_s, &r.shade_embree_s, &r.fill_ratio, &r.shade_ratio})
      c.push_back(v->empty() ? "" : num(median(*v)));
    std::string times;
    for (double t : r.total_s) {
      if (!times.empty()) times += ';';
      times += num(t);
    }
    c.push_back(times);
    c.push_back(r.samples ? std::to_string(r.samples) : "");
    c.push_back(r.vs_area ? num(r.vs_area->rmse) : "");
    c.push_back(r.vs_area ? num(r.vs_area->psnr) : "");
    c.push_back(r.equal_time_of);
    // Last, so that readers of the older columns by position keep working.
    c.push_back(lmm ? std::to_string(lm_u64(r, "segment_tests_answered_by_one_value")) : "");
    // rt rendered before each repetition (Options::rt_beside): its median,
    // and the median of the repetitions' time / that rt's.
    c.push_back(r.rt_beside_s.empty() ? "" : num(median(r.rt_beside_s)));
    const double beside = r.median_over_rt_beside();
    c.push_back(beside > 0 ? num(beside) : "");
    for (size_t i = 0; i < c.size(); ++i) out << (i ? "," : "") << c[i];
    out << "\n";
  }
  const std::string text = out.str();
  write_file_atomic(file, [&](const std::filesystem::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f.flush()) throw IoError(fmt::format("cannot write {}", file.string()));
  });
}

}  // namespace lmm::bench

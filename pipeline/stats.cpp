// Formatting of RenderStats (see stats.h).
#include "pipeline/stats.h"

#include <fmt/format.h>

namespace lmm {

nlohmann::json RenderStats::to_json() const {
  nlohmann::json j;
  j["render_s"] = render_s;
  nlohmann::json st = nlohmann::json::object();
  for (const auto& [name, s] : stages) st[name] = s;
  j["stages"] = st;
  j["rays"] = {{"primary", rays.primary},
               {"shadow", rays.shadow},
               {"area_shadow", rays.area_shadow},
               {"reflection", rays.reflection},
               {"refraction", rays.refraction}};
  j["triangles"] = triangles;
  j["dropped_degenerate_triangles"] = dropped_degenerate;
  j["threads"] = threads;
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  return j;
}

void RenderStats::print(std::FILE* out) const {
  fmt::print(out, "Statistics\n  Triangles: {} ({} zero-area dropped)   Threads: {}\n", triangles,
             dropped_degenerate, threads);
  fmt::print(out, "  Time per stage\n");
  for (const auto& [name, s] : stages) fmt::print(out, "    {:<16} {:9.4f} s\n", name, s);
  fmt::print(out, "    {:<16} {:9.4f} s  (first ray to last pixel)\n", "render", render_s);
  uint64_t total =
      rays.primary + rays.shadow + rays.area_shadow + rays.reflection + rays.refraction;
  fmt::print(out, "  Rays\n");
  fmt::print(out, "    {:<18} {:>12}\n", "primary", rays.primary);
  fmt::print(out, "    {:<18} {:>12}\n", "shadow", rays.shadow);
  if (rays.area_shadow) fmt::print(out, "    {:<18} {:>12}\n", "area shadow", rays.area_shadow);
  fmt::print(out, "    {:<18} {:>12}\n", "reflection", rays.reflection);
  fmt::print(out, "    {:<18} {:>12}\n", "refraction", rays.refraction);
  fmt::print(out, "    {:<18} {:>12}  ({:.1f} Mrays/s over render)\n", "total", total,
             render_s > 0 ? total / render_s * 1e-6 : 0.0);
  for (auto it = extra.begin(); it != extra.end(); ++it)
    fmt::print(out, "  {}: {}\n", it.key(), it.value().dump());
}

}  // namespace lmm

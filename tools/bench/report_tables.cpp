// The report's tables (results.md and index.html share them):
//   1. times in the paper's layout: scene x size x h x r/h rows, one column
//      per method, the paper's seconds beside ours, time saved over base LMM
//   2. average time saved per scene, ours and the paper's
//   3. errors against RT and against LMM with the embree module
//   4. stages, rays, nodes and memory
//   5, 6. against the area-light reference (report_area.cpp)
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

const Run* find(const std::vector<Run>& runs, const std::string& scene, int size, double h,
                double q, const std::string& method) {
  for (const Run& r : runs)
    if (r.scene == scene && r.size == size && r.method == method &&
        (r.module.empty() || (std::fabs(r.h - h) < 1e-9 && std::fabs(r.r_over_h - q) < 1e-9)))
      return &r;
  return nullptr;
}

std::string secs(const Run* r) {
  if (!r) return "—";
  if (r->total_s.size() == 1) return fmt::format("{:.3f}", r->median_total());
  return fmt::format("{:.3f} ({:.3f}..{:.3f})", r->median_total(), r->min_total(), r->max_total());
}
std::string pct(double saved) {
  return fmt::format("{:.0f}%", 100.0 * saved);
}
std::string g4(double v) {
  if (std::isinf(v)) return "∞";
  return fmt::format("{:.4g}", v);
}
std::string size_label(int s) {
  return fmt::format("{}²", s);
}

// Configurations in the order run: scene, size, h, r/h.
struct Config {
  std::string scene;
  int size;
  double h, q;
};
std::vector<Config> configs(const Options& o) {
  std::vector<Config> c;
  for (const auto& s : o.scenes)
    for (int z : o.sizes)
      for (double h : o.h)
        for (double q : o.r_over_h) c.push_back({s, z, h, q});
  return c;
}

// The lmm methods other than the base: the paper's hybrids (always shown,
// with the paper's figures) and any other module run.
struct Column {
  std::string method, paper;  // paper: "LMM-SM" etc. or ""
};
std::vector<Column> hybrid_columns(const MethodPlan& plan) {
  std::vector<Column> cols = {{"lmm+gl-shadowmap", "LMM-SM"}, {"lmm+vk-shadowvolume", "LMM-SV"}};
  for (const Method& m : plan.methods) {
    if (m.module.empty() || m.module == "embree") continue;
    if (paper_column(m.module).empty()) cols.push_back({m.name, ""});
  }
  return cols;
}

double paper_value(const PaperRow& p, const std::string& col) {
  return col == "LMM-SM" ? p.sm : col == "LMM-SV" ? p.sv : p.lmm;
}

}  // namespace

std::vector<Table> result_tables(const Report& rep) {
  std::vector<Table> out;
  const auto cols = hybrid_columns(rep.plan);

  Table t;
  t.title = "Times (seconds)";
  t.caption =
      "Ours: median (min..max) over the repetitions of the sum of the render's stages "
      "(bvh.build, lightmesh.setup, camera.depth, lightmesh.fill, shade; scene loading and "
      "file writing excluded). Paper: shared/paper.md §5, their hardware (about 2012). Saved: "
      "1 − time / base-LMM time of the same row, as the paper gives it. LMM = lmm+embree, "
      "LMM-SM = lmm+gl-shadowmap, LMM-SV = lmm+vk-shadowvolume; — = not run or not in the paper.";
  t.header = {"scene", "image", "h", "r/h", "RT", "LMM", "LMM paper"};
  for (const Column& c : cols) {
    const std::string n = c.paper.empty() ? c.method : c.paper;
    t.header.push_back(n);
    if (!c.paper.empty()) t.header.push_back(n + " paper");
    t.header.push_back(n + " saved");
    if (!c.paper.empty()) t.header.push_back(n + " saved paper");
  }
  for (const Config& c : configs(rep.opt)) {
    const Run* rt = find(rep.runs, c.scene, c.size, c.h, c.q, "rt");
    const Run* base = find(rep.runs, c.scene, c.size, c.h, c.q, "lmm+embree");
    const PaperRow* p = paper_row(c.scene, c.size, c.h, c.q);
    std::vector<std::string> row = {c.scene,
                                    size_label(c.size),
                                    fmt::format("{:g}", c.h),
                                    fmt::format("{:g}", c.q),
                                    secs(rt),
                                    secs(base),
                                    p ? fmt::format("{:g}", p->lmm) : "—"};
    for (const Column& col : cols) {
      const Run* r = find(rep.runs, c.scene, c.size, c.h, c.q, col.method);
      row.push_back(secs(r));
      if (!col.paper.empty())
        row.push_back(p ? fmt::format("{:g}", paper_value(*p, col.paper)) : "—");
      row.push_back(r && base ? pct(1.0 - r->median_total() / base->median_total()) : "—");
      if (!col.paper.empty())
        row.push_back(p ? pct(1.0 - paper_value(*p, col.paper) / p->lmm) : "—");
    }
    t.rows.push_back(row);
  }
  out.push_back(t);

  Table s;
  s.title = "Average time saved over base LMM";
  s.caption =
      "Mean over the rows of table 1 of 1 − time / base-LMM time. Ours: over the rows run here; "
      "paper: over its whole 8-row matrix per scene, as computed from its table (the paper "
      "states 20 / 21 / 34 % for LMM-SM and 5 / 11 / 28 % for LMM-SV).";
  s.header = {"scene"};
  for (const Column& col : cols) {
    const std::string n = col.paper.empty() ? col.method : col.paper;
    s.header.push_back(n);
    if (!col.paper.empty()) s.header.push_back(n + " paper");
  }
  for (const std::string& scene : rep.opt.scenes) {
    std::vector<std::string> row = {scene};
    for (const Column& col : cols) {
      double sum = 0;
      int n = 0;
      for (const Config& c : configs(rep.opt)) {
        if (c.scene != scene) continue;
        const Run* base = find(rep.runs, c.scene, c.size, c.h, c.q, "lmm+embree");
        const Run* r = find(rep.runs, c.scene, c.size, c.h, c.q, col.method);
        if (r && base) sum += 1.0 - r->median_total() / base->median_total(), ++n;
      }
      row.push_back(n ? pct(sum / n) : "—");
      if (!col.paper.empty()) {
        double ps = 0;
        int pn = 0;
        for (const PaperRow& p : paper_rows())
          if (p.scene == scene) ps += 1.0 - paper_value(p, col.paper) / p.lmm, ++pn;
        row.push_back(pn ? pct(ps / pn) : "—");
      }
    }
    s.rows.push_back(row);
  }
  out.push_back(s);

  Table e;
  e.title = "Errors";
  e.caption =
      "Against RT (the method's deviation) and against lmm+embree (the back end's fidelity), "
      "0–1 scale of linear radiance. RMSE over channel values; PSNR = 20 log10(1/RMSE); max = "
      "largest channel difference; >1/255 = share of pixels with some channel off by more "
      "than 1/255; leak = share of pixels farther than r (projected) from every RT shadow edge "
      "and off by more than 1/255 (docs/benchmarks.md); leak 3D = the same with the distance "
      "taken between the hit points in the scene (no foreshortening); nodes = (node, light) pairs "
      "whose "
      "visibility differs from the embree module's by more than 1/255, over the candidate "
      "nodes of a sample of pixels.";
  e.header = {"scene",          "image",       "h",           "r/h",          "method",
              "RMSE vs RT",     "PSNR vs RT",  "max vs RT",   ">1/255 vs RT", "leak",
              "leak 3D",        "RMSE vs LMM", "PSNR vs LMM", "max vs LMM",   ">1/255 vs LMM",
              "nodes differing"};
  for (const Run& r : rep.runs) {
    if (r.module.empty()) continue;
    std::vector<std::string> row = {r.scene, size_label(r.size), fmt::format("{:g}", r.h),
                                    fmt::format("{:g}", r.r_over_h), r.method};
    for (const auto* er : {&r.vs_rt}) {
      row.push_back((*er) ? g4((*er)->rmse) : "—");
      row.push_back((*er) ? fmt::format("{:.1f}", (*er)->psnr) : "—");
      row.push_back((*er) ? g4((*er)->max_abs) : "—");
      row.push_back((*er) ? g4((*er)->frac_over_1_255) : "—");
    }
    row.push_back(r.leak ? g4(r.leak->share) : "—");
    row.push_back(r.leak_3d ? g4(r.leak_3d->share) : "—");
    if (r.module == "embree") {
      for (int i = 0; i < 4; ++i) row.push_back("(reference)");
    } else {
      row.push_back(r.vs_embree ? g4(r.vs_embree->rmse) : "—");
      row.push_back(
          r.vs_embree
              ? (std::isinf(r.vs_embree->psnr) ? "∞" : fmt::format("{:.1f}", r.vs_embree->psnr))
              : "—");
      row.push_back(r.vs_embree ? g4(r.vs_embree->max_abs) : "—");
      row.push_back(r.vs_embree ? g4(r.vs_embree->frac_over_1_255) : "—");
    }
    row.push_back(r.nodes ? fmt::format("{} / {} ({:.3g})", r.nodes->differ, r.nodes->samples,
                                        r.nodes->share())
                          : (r.module == "embree" ? "(reference)" : "—"));
    e.rows.push_back(row);
  }
  out.push_back(e);

  Table w;
  w.title = "Stages, rays, nodes, memory";
  w.caption =
      "Stage times are medians over the repetitions (s); counters are from the first repetition "
      "(renders are deterministic). Light mesh = the node stores' bytes (bricks, index, palette) "
      "+ per-pixel set masks; peak RSS = the process's resident peak during the render "
      "(VmHWM, reset before each), scene and bench images included. fill / rays and "
      "shade / rays: the stage's time over the time its own Embree queries take replayed alone, "
      "each repetition over its own replay, median (min..max) over the repetitions "
      "(`lmm render --replay-fill --replay-shade`).";
  w.header = {"scene",
              "image",
              "h",
              "r/h",
              "method",
              "bvh.build",
              "lightmesh.setup",
              "camera.depth",
              "lightmesh.fill",
              "shade",
              "fill / rays",
              "shade / rays",
              "shadow rays",
              "segment tests (+ answered by the one-value rule)",
              "nodes touched",
              "light mesh MiB",
              "peak RSS MiB"};
  for (const Run& r : rep.runs) {
    const bool lmm = !r.module.empty();
    auto st = [&](const char* n) {
      const double v = r.median_stage(n);
      return v < 0 ? std::string("—") : fmt::format("{:.3f}", v);
    };
    // The median over the repetitions of the stage's time over its own
    // repetition's replay, with the spread.
    auto ratio = [&](const std::vector<double>& v) {
      if (v.empty()) return std::string("—");
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      return v.size() > 1 ? fmt::format("{:.2f}× ({:.2f}..{:.2f})", median(v), *lo, *hi)
                          : fmt::format("{:.2f}×", v[0]);
    };
    const auto& lm =
        r.stats.extra.contains("lightmesh") ? r.stats.extra["lightmesh"] : nlohmann::json::object();
    uint64_t touched = 0;
    if (lm.contains("nodes_touched"))
      for (const auto& x : lm["nodes_touched"]) touched += x.get<uint64_t>();
    const double mib =
        lm.contains("bytes")
            ? double(lm["bytes"].get<uint64_t>() + lm.value("mask_bytes", uint64_t(0))) /
                  (1024.0 * 1024.0)
            : 0.0;
    w.rows.push_back(
        {r.scene, size_label(r.size), lmm ? fmt::format("{:g}", r.h) : "",
         lmm ? fmt::format("{:g}", r.r_over_h) : "", r.method, st("bvh.build"),
         st("lightmesh.setup"), st("camera.depth"), st("lightmesh.fill"), st("shade"),
         ratio(r.fill_ratio), ratio(r.shade_ratio),
         fmt::format("{:.2f} M", double(r.stats.rays.shadow + r.stats.rays.area_shadow) * 1e-6),
         lmm ? fmt::format("{:.2f} M (+ {:.2f} M)", lm.value("segment_tests", uint64_t(0)) * 1e-6,
                           lm.value("segment_tests_answered_by_one_value", uint64_t(0)) * 1e-6)
             : "—",
         lmm ? std::to_string(touched) : "—", lmm ? fmt::format("{:.1f}", mib) : "—",
         fmt::format("{:.0f}", double(r.peak_rss) / (1024.0 * 1024.0))});
  }
  out.push_back(w);
  for (Table& x : area_tables(rep)) out.push_back(std::move(x));
  return out;
}

std::string to_markdown(const Table& t) {
  std::string s = "### " + t.title + "\n\n" + t.caption + "\n\n|";
  for (const auto& h : t.header) s += " " + h + " |";
  s += "\n|";
  for (size_t i = 0; i < t.header.size(); ++i) s += "---|";
  s += "\n";
  for (const auto& row : t.rows) {
    s += "|";
    for (const auto& c : row) s += " " + c + " |";
    s += "\n";
  }
  return s + "\n";
}

std::string html_escape(const std::string& in) {
  std::string o;
  for (char c : in) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

std::string to_html(const Table& t) {
  std::string s = "<h3>" + html_escape(t.title) + "</h3>\n<p class=\"cap\">" +
                  html_escape(t.caption) + "</p>\n<table>\n<tr>";
  for (const auto& h : t.header) s += "<th>" + html_escape(h) + "</th>";
  s += "</tr>\n";
  for (const auto& row : t.rows) {
    s += "<tr>";
    for (const auto& c : row) s += "<td>" + html_escape(c) + "</td>";
    s += "</tr>\n";
  }
  return s + "</table>\n";
}

}  // namespace lmm::bench

// `lmm bench` driver (bench.h): the loops over scene x size x h x r/h x
// method, the renders (in-process), the errors against the two references,
// the pictures, then the reports.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "pipeline/render.h"
#include "tools/bench/bench.h"
#include "tools/bench/pictures.h"

#ifndef LMM_DEFAULT_SCENES_DIR
#define LMM_DEFAULT_SCENES_DIR "scenes"
#endif

namespace lmm::bench {

namespace fs = std::filesystem;

namespace {

fs::path scenes_dir(const Options& o) {
  if (!o.scenes_dir.empty()) return o.scenes_dir;
  if (fs::exists("scenes/gazebo.json")) return "scenes";
  return LMM_DEFAULT_SCENES_DIR;
}

// Peak resident memory of this process since the last reset (Linux VmHWM);
// writing 5 to clear_refs resets it, so each render reports its own peak.
void reset_peak_rss() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return;
  std::fputs("5", f);
  std::fclose(f);
}
size_t peak_rss() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return size_t(std::stoull(line.substr(6))) * 1024;
  return 0;
}

std::string fmt_num(double v) {
  return fmt::format("{:g}", v);
}

struct Progress {
  int done = 0, total = 0;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
};

// Renders `m` o.repeat times and records
// the times; the image is the first repetition's (renders are deterministic).
Run render_run(Scene& scene, const std::string& scene_name, const Method& m, double h, double q,
               const Options& o, Image& image) {
  Run run;
  run.scene = scene_name;
  run.size = scene.camera.width;
  run.h = m.module.empty() ? 0.0 : h;
  run.r_over_h = m.module.empty() ? 0.0 : q;
  run.method = m.name;
  run.module = m.module;
  scene.render.method = m.module.empty() ? "rt" : "lmm";
  if (!m.module.empty()) {
    scene.render.visibility = m.module;
    scene.render.lightmesh.h = h;
    scene.render.lightmesh.r_over_h = q;
  }
  RenderOptions ro;
  ro.threads = o.threads;
  for (int i = 0; i < o.repeat; ++i) {
    reset_peak_rss();
    // Each repetition of an lmm run also replays its fill and shade stages'
    // Embree queries alone, after the timed stages (render.h).
    ro.replay_fill = ro.replay_shade = !m.module.empty();
    RenderResult r = render(scene, ro);
    for (const char* key : {"fill_replay", "shade_replay"}) {
      if (!r.stats.extra.contains(key)) continue;
      const auto& x = r.stats.extra[key];
      const bool fill = key[0] == 'f';
      (fill ? run.fill_embree_s : run.shade_embree_s).push_back(x["embree_s"].get<double>());
      (fill ? run.fill_ratio : run.shade_ratio).push_back(x["ratio"].get<double>());
    }
    run.peak_rss = std::max(run.peak_rss, peak_rss());
    double total = 0;
    for (const auto& [name, s] : r.stats.stages) {
      total += s;
      auto it = std::find_if(run.stages.begin(), run.stages.end(),
                             [&](const auto& st) { return st.first == name; });
      if (it == run.stages.end()) {
        run.stages.push_back({name, {}});
        it = run.stages.end() - 1;
      }
      it->second.push_back(s);
    }
    run.total_s.push_back(total);
    run.render_s.push_back(r.stats.render_s);
    if (i == 0) {
      run.stats = std::move(r.stats);
      image = std::move(r.image);
    }
  }
  return run;
}

void print_progress(Progress& p, const Run& r) {
  ++p.done;
  std::string line = fmt::format("[{}/{}] {} {}² ", p.done, p.total, r.scene, r.size);
  if (!r.module.empty()) line += fmt::format("h={:g} r/h={:g} ", r.h, r.r_over_h);
  line += fmt::format("{}: {:.3f} s", r.method, r.median_total());
  if (r.total_s.size() > 1) line += fmt::format(" ({:.3f}..{:.3f})", r.min_total(), r.max_total());
  if (r.vs_rt && !r.module.empty()) line += fmt::format(", rmse vs rt {:.4g}", r.vs_rt->rmse);
  if (r.leak && r.leak_3d && !r.module.empty())
    line += fmt::format(", leak {:.4g} (3D {:.4g})", r.leak->share, r.leak_3d->share);
  if (r.vs_embree && r.module != "embree")
    line += fmt::format(", rmse vs lmm+embree {:.3g}", r.vs_embree->rmse);
  if (r.nodes) line += fmt::format(", nodes differing {}/{}", r.nodes->differ, r.nodes->samples);
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.t0).count();
  fmt::print(stderr, "{}  [{:.0f} s]\n", line, el);
}

std::string file_stem(const Run& r) {
  std::string m = r.method;
  std::replace(m.begin(), m.end(), '+', '-');
  if (r.module.empty()) return fmt::format("{}_{}_{}", r.scene, r.size, m);
  return fmt::format("{}_{}_h{}_r{}_{}", r.scene, r.size, fmt_num(r.h), fmt_num(r.r_over_h), m);
}

}  // namespace

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double Run::median_total() const {
  return median(total_s);
}
double Run::min_total() const {
  return *std::min_element(total_s.begin(), total_s.end());
}
double Run::max_total() const {
  return *std::max_element(total_s.begin(), total_s.end());
}
double Run::median_stage(const std::string& name) const {
  for (const auto& [n, v] : stages)
    if (n == name) return median(v);
  return -1.0;
}

namespace {

int run_in_out(const Options& o) {
  const fs::path dir = scenes_dir(o);
  for (const std::string& s : o.scenes)
    if (!fs::exists(dir / (s + ".json")))
      throw InputError(fmt::format(
          "--scenes {}: {} does not exist; build first (the benchmark scenes are generated at "
          "build time) or pass --scenes-dir",
          s, (dir / (s + ".json")).string()));
  std::error_code ec;
  fs::create_directories(o.out / "images", ec);
  if (ec)
    throw InputError(
        fmt::format("--out {}: cannot create the folder: {}", o.out.string(), ec.message()));

  ModuleRegistry reg(ModuleRegistry::default_search_path());
  const MethodPlan plan = plan_methods(o, reg);
  for (const std::string& n : plan.notes) fmt::print(stderr, "bench: {}\n", n);

  Progress prog;
  const size_t configs = o.h.size() * o.r_over_h.size();
  prog.total = int(o.scenes.size() * o.sizes.size() * (1 + configs * (plan.methods.size() - 1)));
  std::vector<Run> runs;
  std::vector<std::string> notes = plan.notes;
  const PictureOptions pic{o.out, o.thumb, o.heat_scale};

  bool warm = false;
  for (const std::string& name : o.scenes) {
    Scene scene = load_scene(dir / (name + ".json"));
    if (!warm) {
      // Untimed: the first render of a process pays one-off costs (TBB's
      // worker threads, Embree's first device) that belong to no method.
      scene.camera.width = scene.camera.height = 64;
      scene.render.method = "rt";
      RenderOptions ro;
      ro.threads = o.threads;
      (void)render(scene, ro);
      warm = true;
    }
    for (int size : o.sizes) {
      scene.camera.width = scene.camera.height = size;
      Image rt_img;
      Run rt = render_run(scene, name, plan.methods[0], 0, 0, o, rt_img);
      const RtShadows shadows = rt_shadows(scene, o.threads);
      rt.vs_rt = compare_images(rt_img, rt_img);
      rt.leak = leak_share(rt_img, rt_img, shadows.edge_distance, radius_px(shadows, 0.0));
      rt.leak_3d = leak_share_3d(rt_img, rt_img, shadows.points, shadows.edge, shadows.domain, 0.0);
      rt.image = write_render(pic, rt_img, file_stem(rt), scene.encoding);
      print_progress(prog, rt);
      runs.push_back(std::move(rt));

      for (double h : o.h)
        for (double q : o.r_over_h) {
          Image ref;
          for (size_t k = 1; k < plan.methods.size(); ++k) {
            const Method& m = plan.methods[k];
            Image img;
            Run r = render_run(scene, name, m, h, q, o, img);
            const std::string stem = file_stem(r);
            r.vs_rt = compare_images(rt_img, img);
            const std::vector<float> rpx = radius_px(shadows, h * q);
            r.leak = leak_share(rt_img, img, shadows.edge_distance, rpx);
            r.leak_map =
                write_leak_map(pic, rt_img, img, shadows.edge_distance, rpx, "leak_" + stem);
            r.leak_3d =
                leak_share_3d(rt_img, img, shadows.points, shadows.edge, shadows.domain, h * q);
            r.image = write_render(pic, img, stem, scene.encoding);
            r.heat_rt = write_heatmap(pic, rt_img, img, "heat_rt_" + stem);
            if (k == 1) {
              ref = std::move(img);
              r.vs_embree = compare_images(ref, ref);
            } else {
              r.vs_embree = compare_images(ref, img);
              r.heat_embree = write_heatmap(pic, ref, img, "heat_embree_" + stem);
              r.nodes = node_disagreement(scene, m.info, plan.methods[1].info, h, q, o.threads,
                                          o.node_samples);
            }
            print_progress(prog, r);
            runs.push_back(std::move(r));
          }
        }
    }
  }

  Report rep{o, plan, runs, machine_description(), notes};
  write_csv(rep, o.out / "bench.csv");
  write_markdown(rep, o.out / "results.md");
  const bool plot = write_plot(rep, o.out);
  write_html(rep, o.out / "index.html", plot);
  fmt::print(stderr, "bench: wrote {}/{{bench.csv, results.md, speed_vs_error.png, index.html}}\n",
             o.out.string());
  if (!plot) {
    fmt::print(stderr,
               "lmm: error: the plot could not be made (see {}); the other outputs are "
               "written\n",
               (o.out / "plot.log").string());
    return 1;
  }
  return 0;
}

}  // namespace

int run(const Options& o) {
  // A bench that fails leaves none of the folders it made: images/ and --out
  // are removed again where they are still empty.
  const bool had_out = fs::exists(o.out), had_images = fs::exists(o.out / "images");
  try {
    return run_in_out(o);
  } catch (...) {
    std::error_code ignored;
    if (!had_images) fs::remove(o.out / "images", ignored);
    if (!had_out) fs::remove(o.out, ignored);
    throw;
  }
}

}  // namespace lmm::bench

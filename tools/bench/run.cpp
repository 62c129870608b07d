// `lmm bench` driver (bench.h): the loops over scene x size x h x r/h x
// method, the renders (in-process), the errors against the two references,
// the pictures, then the reports.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "pipeline/area_light.h"
#include "pipeline/render.h"
#include "tools/bench/bench.h"
#include "tools/bench/bench_mpi.h"
#include "tools/bench/pictures.h"
#include "tools/bench/replay.h"

#ifndef LMM_DEFAULT_SCENES_DIR
#define LMM_DEFAULT_SCENES_DIR "scenes"
#endif

namespace lmm::bench {

namespace fs = std::filesystem;

fs::path scenes_dir(const Options& o) {
  if (!o.scenes_dir.empty()) return o.scenes_dir;
  if (fs::exists("scenes/gazebo.json")) return "scenes";
  return LMM_DEFAULT_SCENES_DIR;
}

namespace {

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

}  // namespace

// Renders `m` o.repeat times and records
// the times; the image is the first repetition's (renders are deterministic).
Run named_run(const std::string& scene_name, int size, const Method& m, double h, double q) {
  Run run;
  run.scene = scene_name;
  run.size = size;
  run.h = m.module.empty() ? 0.0 : h;
  run.r_over_h = m.module.empty() ? 0.0 : q;
  run.method = m.name;
  run.module = m.module;
  run.samples = m.samples;
  return run;
}

Run render_run(Scene& scene, const std::string& scene_name, const Method& m, double h, double q,
               const Options& o, Image& image) {
  Run run = named_run(scene_name, scene.camera.width, m, h, q);
  scene.render.method = m.samples ? "area" : m.module.empty() ? "rt" : "lmm";
  scene.render.light_samples = m.samples ? m.samples : scene.render.light_samples;
  if (!m.module.empty()) {
    scene.render.lightmesh.penumbra = m.light ? "light" : "fixed";
    scene.render.visibility = m.module;
    scene.render.lightmesh.h = h;
    scene.render.lightmesh.r_over_h = q;
  }
  RenderOptions ro;
  ro.threads = o.threads;
  // Each repetition of an lmm run also replays its fill and shade stages'
  // Embree queries alone, after the timed stages (replay.h).
  ro.after_render = replay_stages(!m.module.empty(), !m.module.empty());
  const bool beside = o.rt_beside && m.name != "rt";
  RenderSettings rt_settings = scene.render;
  rt_settings.method = "rt";
  RenderOptions rt_ro;
  rt_ro.threads = o.threads;
  for (int i = 0; i < o.repeat; ++i) {
    if (beside) {
      std::swap(scene.render, rt_settings);
      const RenderResult rt = render(scene, rt_ro);
      std::swap(scene.render, rt_settings);
      double total = 0;
      for (const auto& st : rt.stats.stages) total += st.second;
      run.rt_beside_s.push_back(total);
    }
    reset_peak_rss();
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

namespace {

// The loop's renders: here, or under MPI (bench_mpi.h) the ranks' results.
Run render_row(Renders* from, Scene& scene, const std::string& scene_name, const Method& m,
               double h, double q, const Options& o, Image& image) {
  return from ? from->run(scene, scene_name, m, h, q, o, image)
              : render_run(scene, scene_name, m, h, q, o, image);
}
Reference reference_of(Renders* from, const Scene& scene, const std::string& scene_name,
                       int samples, const Options& o) {
  return from ? from->reference(scene, scene_name, samples, o)
              : area_reference(scene, scene_name, samples, o);
}

void print_progress(Progress& p, const Run& r) {
  ++p.done;
  std::string line = fmt::format("[{}/{}] {} {}² ", p.done, p.total, r.scene, r.size);
  if (!r.module.empty()) line += fmt::format("h={:g} r/h={:g} ", r.h, r.r_over_h);
  line += fmt::format("{}: {:.3f} s", r.method, r.median_total());
  if (r.total_s.size() > 1) line += fmt::format(" ({:.3f}..{:.3f})", r.min_total(), r.max_total());
  if (!r.rt_beside_s.empty()) line += fmt::format(", {:.2f}x rt beside", r.median_over_rt_beside());
  if (r.vs_rt && !r.module.empty()) line += fmt::format(", rmse vs rt {:.4g}", r.vs_rt->rmse);
  if (r.vs_area) line += fmt::format(", rmse vs area ref {:.4g}", r.vs_area->rmse);
  if (!r.equal_time_of.empty()) line += fmt::format(" (equal time of {})", r.equal_time_of);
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
  std::replace(m.begin(), m.end(), ':', '-');
  if (r.module.empty()) return fmt::format("{}_{}_{}", r.scene, r.size, m);
  return fmt::format("{}_{}_h{}_r{}_{}", r.scene, r.size, fmt_num(r.h), fmt_num(r.r_over_h), m);
}

}  // namespace

// Method area with the most samples whose modelled time is at most `seconds`.
// The model is fitted by least squares to the area rows' median times:
// t(N) = a + p ceil(N / 16) + s N, a for the image's primary work, p per
// 16-wide packet of shadow rays (a partial packet costs Embree nearly what a
// full one does) and s per sample's own set-up. With fewer than three rows, or
// a fit with a negative cost, the packets are left out: t(N) = a + s N.
Method equal_time_method(const std::vector<Run>& area_rows, double seconds) {
  auto packets = [](double n) { return std::ceil(n / 16.0); };
  double a = 0, p = 0, s = 0;
  auto fit = [&](bool with_packets) {
    // Normal equations of the columns (1, [packets], N).
    const int k = with_packets ? 3 : 2;
    double A[3][4] = {};
    for (const Run& r : area_rows) {
      const double n = r.samples, t = r.median_total();
      const double x[3] = {1.0, with_packets ? packets(n) : n, n};
      for (int i = 0; i < k; ++i) {
        for (int j = 0; j < k; ++j) A[i][j] += x[i] * x[j];
        A[i][k] += x[i] * t;
      }
    }
    for (int c = 0; c < k; ++c) {  // Gauss-Jordan with partial pivoting
      int piv = c;
      for (int i = c + 1; i < k; ++i)
        if (std::fabs(A[i][c]) > std::fabs(A[piv][c])) piv = i;
      if (std::fabs(A[piv][c]) < 1e-12) return false;
      std::swap(A[c], A[piv]);
      for (int i = 0; i < k; ++i) {
        if (i == c) continue;
        const double f = A[i][c] / A[c][c];
        for (int j = c; j <= k; ++j) A[i][j] -= f * A[c][j];
      }
    }
    a = A[0][k] / A[0][0];
    if (with_packets)
      p = A[1][k] / A[1][1], s = A[2][k] / A[2][2];
    else
      p = 0, s = A[1][k] / A[1][1];
    return p >= 0 && s >= 0 && (p > 0 || s > 0);
  };
  if (!(area_rows.size() >= 3 && fit(true)) && !fit(false)) p = 0, s = 1, a = 0;
  int samples = 1;
  for (int n = 2; n <= kMaxLightSamples; ++n)
    if (a + p * packets(n) + s * n <= seconds) samples = n;
  return {fmt::format("area:{}", samples), "", {}, samples};
}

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
double Run::median_over_rt_beside() const {
  if (rt_beside_s.empty() || rt_beside_s.size() != total_s.size()) return -1.0;
  std::vector<double> q;
  for (size_t i = 0; i < total_s.size(); ++i) q.push_back(total_s[i] / rt_beside_s[i]);
  return median(q);
}
double Run::over_rt(const Run* rt_row) const {
  if (method == "rt") return 1.0;
  const double beside = median_over_rt_beside();
  if (beside > 0) return beside;
  return rt_row && rt_row->median_total() > 0 ? median_total() / rt_row->median_total() : -1.0;
}
double Run::median_stage(const std::string& name) const {
  for (const auto& [n, v] : stages)
    if (n == name) return median(v);
  return -1.0;
}

int run_in_out(const Options& o, Renders* from) {
  const fs::path dir = scenes_dir(o);
  for (const std::string& s : o.scenes)
    if (!fs::exists(dir / (s + ".json")))
      throw InputError(fmt::format(
          "--scenes {}: {} does not exist; build first (the benchmark scenes are generated at "
          "build time) or pass --scenes-dir",
          s, (dir / (s + ".json")).string()));
  check_cache_dir(o);  // before --out gets its first image
  std::error_code ec;
  fs::create_directories(o.out / "images", ec);
  if (ec)
    throw InputError(
        fmt::format("--out {}: cannot create the folder: {}", o.out.string(), ec.message()));

  ModuleRegistry reg(ModuleRegistry::default_search_path());
  const MethodPlan plan = plan_methods(o, reg);
  for (const std::string& n : plan.notes) fmt::print(stderr, "bench: {}\n", n);

  std::vector<const Method*> area_methods, lmm_methods;
  for (size_t k = 1; k < plan.methods.size(); ++k)
    (plan.methods[k].samples ? area_methods : lmm_methods).push_back(&plan.methods[k]);
  Progress prog;
  const size_t configs = o.h.size() * o.r_over_h.size();
  const bool equal_time = o.equal_time && area_methods.size() >= 2;
  prog.total = int(o.scenes.size() * o.sizes.size() *
                   (1 + area_methods.size() + configs * lmm_methods.size() * (equal_time ? 2 : 1)));
  std::vector<Run> runs;
  std::vector<std::string> notes = plan.notes;
  notes.push_back(o.aa > 1 ? fmt::format("anti-aliasing: up to {0}x{0} sub-samples where a pixel "
                                         "differs from a neighbour by more than {1:g} (--aa {0})",
                                         o.aa, o.aa_threshold)
                           : "anti-aliasing: none, one sample at each pixel's centre (--aa 1)");
  if (from)
    for (const std::string& n : from->notes()) notes.push_back(n);
  const PictureOptions pic{o.out, o.thumb, o.heat_scale};

  bool warm = false;
  for (const std::string& name : o.scenes) {
    Scene scene = load_scene(dir / (name + ".json"));
    scene.render.aa = o.aa, scene.render.aa_threshold = o.aa_threshold;
    if (!warm && !from) {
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
      Run rt = render_row(from, scene, name, plan.methods[0], 0, 0, o, rt_img);
      const RtShadows shadows = rt_shadows(scene, o.threads);
      rt.vs_rt = compare_images(rt_img, rt_img);
      rt.leak = leak_share(rt_img, rt_img, shadows.edge_distance, radius_px(shadows, 0.0));
      rt.leak_3d = leak_share_3d(rt_img, rt_img, shadows.points, shadows.edge, shadows.domain, 0.0);
      rt.image = write_render(pic, rt_img, file_stem(rt), scene.encoding);
      const Reference area_ref = reference_of(from, scene, name, o.reference_samples, o);
      fmt::print(stderr, "bench: area reference ({} samples) {} {}\n", o.reference_samples,
                 area_ref.from_cache
                     ? "read from"
                     : fmt::format("rendered in {:.1f} s, cached in", area_ref.seconds),
                 area_ref.file.string());
      rt.vs_area = compare_images(area_ref.image, rt_img);
      std::optional<double> ref_error;  // --check-reference: area:N against area:4N
      if (o.check_reference && 4 * o.reference_samples <= kMaxLightSamples)
        ref_error =
            compare_images(reference_of(from, scene, name, 4 * o.reference_samples, o).image,
                           area_ref.image)
                .rmse;
      const size_t first_run = runs.size();
      print_progress(prog, rt);
      runs.push_back(std::move(rt));

      // Area rows: like rt, once per scene and size.
      const size_t first_area = runs.size();
      for (const Method* m : area_methods) {
        Image img;
        Run r = render_row(from, scene, name, *m, 0, 0, o, img);
        r.vs_rt = compare_images(rt_img, img);
        r.vs_area = compare_images(area_ref.image, img);
        r.image = write_render(pic, img, file_stem(r), scene.encoding);
        print_progress(prog, r);
        runs.push_back(std::move(r));
      }
      const std::vector<Run> area_rows(runs.begin() + long(first_area), runs.end());

      for (double h : o.h)
        for (double q : o.r_over_h) {
          Image ref, ref_light;  // lmm+embree's image, and lmm+embree:light's
          for (size_t k = 0; k < lmm_methods.size(); ++k) {
            const Method& m = *lmm_methods[k];
            // --penumbra light has no r/h: its rows run with the first one.
            if (m.light && q != o.r_over_h.front()) continue;
            Image img;
            Run r = render_row(from, scene, name, m, h, q, o, img);
            const std::string stem = file_stem(r);
            r.vs_rt = compare_images(rt_img, img);
            r.vs_area = compare_images(area_ref.image, img);
            const std::vector<float> rpx = radius_px(shadows, h * q);
            r.leak = leak_share(rt_img, img, shadows.edge_distance, rpx);
            r.leak_map =
                write_leak_map(pic, rt_img, img, shadows.edge_distance, rpx, "leak_" + stem);
            r.leak_3d =
                leak_share_3d(rt_img, img, shadows.points, shadows.edge, shadows.domain, h * q);
            r.image = write_render(pic, img, stem, scene.encoding);
            r.heat_rt = write_heatmap(pic, rt_img, img, "heat_rt_" + stem);
            if (m.light) {
              // Compared with lmm+embree:light when that ran first.
              if (m.module == "embree") ref_light = img;
              if (!ref_light.rgb.empty()) r.vs_embree = compare_images(ref_light, img);
            } else if (k == 0) {
              ref = std::move(img);
              r.vs_embree = compare_images(ref, ref);
            } else {
              r.vs_embree = compare_images(ref, img);
              r.heat_embree = write_heatmap(pic, ref, img, "heat_embree_" + stem);
              r.nodes = from ? from->nodes(m.name, h, q)
                             : node_disagreement(scene, m.info, plan.methods[1].info, h, q,
                                                 o.threads, o.node_samples);
            }
            print_progress(prog, r);
            const double lmm_time = r.median_total();
            const std::string of = fmt::format("{} h={:g} r/h={:g}", r.method, h, q);
            runs.push_back(std::move(r));
            if (!equal_time) continue;
            // The area sample count of the same cost, from the area rows'
            // times (equal_time_method's cost model).
            const Method eq = equal_time_method(area_rows, lmm_time);
            Image area_img;
            Run a = render_row(from, scene, name, eq, 0, 0, o, area_img);
            a.equal_time_of = of;
            a.vs_rt = compare_images(rt_img, area_img);
            a.vs_area = compare_images(area_ref.image, area_img);
            print_progress(prog, a);
            runs.push_back(std::move(a));
          }
        }
      if (ref_error) {
        double smallest = INFINITY;
        for (size_t i = first_run; i < runs.size(); ++i)
          if (runs[i].vs_area) smallest = std::min(smallest, runs[i].vs_area->rmse);
        notes.push_back(fmt::format(
            "reference check, {} {}²: area:{} differs from area:{} by RMSE {:.3g}; the smallest "
            "RMSE against it reported here is {:.3g}, a tenth of which is {:.3g}: {}",
            name, size, o.reference_samples, 4 * o.reference_samples, *ref_error, smallest,
            smallest / 10,
            *ref_error < smallest / 10 ? "converged enough" : "NOT converged enough"));
        fmt::print(stderr, "bench: {}\n", notes.back());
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

int run(const Options& o) {
  // A bench that fails leaves none of the folders it made: images/ and --out
  // are removed again where they are still empty.
  const bool had_out = fs::exists(o.out), had_images = fs::exists(o.out / "images");
  try {
    return o.peers ? run_mpi(o) : run_in_out(o, nullptr);
  } catch (...) {
    std::error_code ignored;
    if (!had_images) fs::remove(o.out / "images", ignored);
    if (!had_out) fs::remove(o.out, ignored);
    throw;
  }
}

}  // namespace lmm::bench

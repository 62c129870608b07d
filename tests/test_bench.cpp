// The leak metric (core/metrics_leak.h) on tiny hand-made inputs, and
// `lmm bench --quick` end to end: every output file, the CSV's header and rows.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/metrics.h"
#include "core/metrics_leak.h"
#include "core/scene.h"
#include "pipeline/module_registry.h"
#include "tests/test_util.h"
#include "tools/bench/bench.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;

TEST_CASE("leak: shadow-edge mask marks both sides of a lit/shadow change", "[metrics][leak]") {
  // 4x2 pixels, 2 lights. Light 0 lit on the left half only; light 1 lit
  // everywhere but off by less than 1/255 at (3,0) (no edge); (0,1) is
  // background (valid 0) with a different value that must not make edges.
  const int W = 4, H = 2, L = 2;
  std::vector<float> vis = {1, 1, 1, 1, 0, 1, 0, 1.0f - 0.5f / 255.0f,  // row 0
                            0, 0, 1, 1, 0, 1, 0, 1};                    // row 1
  std::vector<uint8_t> valid = {1, 1, 1, 1, 0, 1, 1, 1};
  std::vector<uint8_t> m = shadow_edge_mask(W, H, L, vis, valid);
  // Row 0: (1,0) lit | (2,0) shadow -> both edges. Row 1: (1,1) | (2,1) too;
  // (0,1) is background; (0,0) vs (0,1) is not compared.
  REQUIRE(m == std::vector<uint8_t>{0, 1, 1, 0, 0, 1, 1, 0});
  REQUIRE_THROWS_AS(shadow_edge_mask(W, H, L, vis, std::vector<uint8_t>(3)), InputError);
}

TEST_CASE("leak: exact Euclidean distance to the mask", "[metrics][leak]") {
  const int W = 5, H = 3;
  std::vector<uint8_t> mask(W * H, 0);
  mask[1 * W + 1] = 1;  // (1,1)
  mask[0 * W + 4] = 1;  // (4,0)
  std::vector<float> d = distance_to_mask(W, H, mask);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double a = std::hypot(x - 1, y - 1), b = std::hypot(x - 4, y - 0);
      INFO("pixel " << x << "," << y);
      REQUIRE(d[y * W + x] == Approx(std::min(a, b)).margin(1e-6));
    }
  REQUIRE(d[2 * W + 2] == Approx(std::sqrt(2.0)).margin(1e-6));  // (2,2): (1,1) is nearest
  REQUIRE(d[0 * W + 4] == 0.0f);
  std::vector<float> none = distance_to_mask(W, H, std::vector<uint8_t>(W * H, 0));
  REQUIRE(std::isinf(none[7]));
}

TEST_CASE("leak: 0 for RT against RT, exactly the planted share otherwise", "[metrics][leak]") {
  const int W = 10, H = 10;
  Image rt(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) rt.set(x, y, glm::vec3(x < 3 ? 0.2f : 0.8f));
  // The shadow edge is the column pair x = 2 | 3; r = 2 pixels everywhere.
  std::vector<uint8_t> edge(W * H, 0);
  for (int y = 0; y < H; ++y) edge[y * W + 2] = edge[y * W + 3] = 1;
  const std::vector<float> dist = distance_to_mask(W, H, edge);
  std::vector<float> radius(W * H, 2.0f);
  radius[0 * W + 9] = -1.0f;  // (9,0) is outside the domain (e.g. a mirror)

  LeakResult same = leak_share(rt, rt, dist, radius);
  REQUIRE(same.share == 0.0);
  REQUIRE(same.pixels == 0);
  REQUIRE(same.domain == 99);

  Image lmm = rt;
  const glm::vec3 off(0.0f, 2.0f / 255.0f, 0.0f);
  lmm.set(4, 4, rt.at(4, 4) + off);  // 1 pixel from the edge: the band, no leak
  lmm.set(5, 5, rt.at(5, 5) + off);  // 2 pixels: not farther than r, no leak
  lmm.set(6, 1, rt.at(6, 1) + off);  // 3 pixels: leak
  lmm.set(9, 9, rt.at(9, 9) - off);  // 6 pixels: leak
  lmm.set(8, 0, rt.at(8, 0) + glm::vec3(0.9f / 255.0f));  // far but within 1/255: no leak
  lmm.set(9, 0, rt.at(9, 0) + off);  // 6 pixels but outside the domain: no leak
  LeakResult r = leak_share(rt, lmm, dist, radius);
  REQUIRE(r.pixels == 2);
  REQUIRE(r.share == Approx(2.0 / 100.0).epsilon(1e-12));
  REQUIRE_THROWS_AS(leak_share(rt, Image(3, 3), dist, radius), InputError);
}

TEST_CASE("leak 3D: distance between hit points, not pixels", "[metrics][leak]") {
  // 6x1 pixels whose hit points lie on the x axis; the edge pixel is pixel 0
  // at x = -0.2 and r = 1.5 (cubes of side r: neighbours across a cube face
  // and across 0 must be found).
  const int W = 6;
  Image rt(W, 1), lmm(W, 1);
  std::vector<glm::vec3> pts = {{-0.2f, 0, 0}, {0.2f, 0, 0}, {1.2f, 0, 0},
                                {1.4f, 0, 0},  {5.0f, 0, 0}, {9.0f, 0, 0}};
  std::vector<uint8_t> edge = {1, 0, 0, 0, 0, 0}, domain = {1, 1, 1, 1, 1, 0};
  REQUIRE(leak_share_3d(rt, rt, pts, edge, domain, 1.5).pixels == 0);
  for (int x = 1; x < W; ++x) lmm.set(x, 0, glm::vec3(0.5f));
  // Distances to the edge point: 0.4, 1.4 (near), 1.6, 5.2 (leak), 9.2 (not in the domain).
  LeakResult r = leak_share_3d(rt, lmm, pts, edge, domain, 1.5);
  REQUIRE(r.pixels == 2);
  REQUIRE(r.domain == 5);
  REQUIRE(r.share == Approx(2.0 / 6.0).epsilon(1e-12));
  // No edge at all: every differing pixel of the domain leaks.
  REQUIRE(leak_share_3d(rt, lmm, pts, std::vector<uint8_t>(W, 0), domain, 1.5).pixels == 4);
}

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  if (!s.empty() && s.back() == sep) out.push_back("");
  return out;
}

}  // namespace

TEST_CASE("cli: lmm bench --quick writes every output", "[bench][cli]") {
  TempDir d("bench");
  const std::string fixtures = LMM_FIXTURE_DIR;
  // An unusable module and one that does not load: each must be named in a note.
  ::setenv("LMM_MODULE_PATH",
           (fixtures + "/lmm_test_unusable.so:" + fixtures + "/lmm_test_bad_abi.so").c_str(), 1);
  // The methods the bench should run: every usable module but the slow reference.
  std::set<std::string> usable;
  const ModuleRegistry reg(ModuleRegistry::default_search_path());
  for (const ModuleInfo& m : reg.modules())
    if (m.usable && m.name != "reference") usable.insert(m.name);
  std::string err;
  const int rc = run_lmm(fmt::format("bench --quick --out {} --cache-dir {}", (d / "out").string(),
                                     (d / "cache").string()),
                         &err);
  ::unsetenv("LMM_MODULE_PATH");
  INFO(err);
  REQUIRE(rc == 0);
  REQUIRE_THAT(err, Contains("skipped module reference") && Contains("too slow"));
  REQUIRE_THAT(err, Contains("skipped module unusable") && Contains("no frobnicator found"));
  REQUIRE_THAT(err, Contains("lmm_test_bad_abi.so") && Contains("not loaded"));
  REQUIRE_THAT(err, Contains("[1/") && Contains("gazebo 256²"));

  for (const char* f : {"bench.csv", "results.md", "speed_vs_error.png", "index.html", "plot.gp"}) {
    INFO(f);
    REQUIRE(fs::exists(d / "out" / f));
    REQUIRE(fs::file_size(d / "out" / f) > 0);
  }
  const std::vector<std::string> lines = split(read_text(d / "out" / "bench.csv"), '\n');
  const std::vector<std::string> header = split(lines.at(0), ',');
  REQUIRE(lines.at(0).rfind("scene,size,h,r_over_h,method,module,repeats,total_s", 0) == 0);
  REQUIRE(std::count(lines.begin(), lines.end(), std::string()) <= 1);  // the final newline
  auto col = [&](const std::vector<std::string>& row, const std::string& name) {
    auto it = std::find(header.begin(), header.end(), name);
    REQUIRE(it != header.end());
    return row.at(size_t(it - header.begin()));
  };
  std::set<std::string> methods;
  size_t rows = 0, equal_time_rows = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const std::vector<std::string> row = split(lines[i], ',');
    REQUIRE(row.size() == header.size());
    REQUIRE(col(row, "scene") == "gazebo");
    REQUIRE(col(row, "size") == "256");
    REQUIRE(std::stod(col(row, "total_s")) > 0.0);
    // Every run is measured against the area reference, and none equals it.
    REQUIRE(std::stod(col(row, "rmse_vs_area")) > 0.0);
    REQUIRE(std::stod(col(row, "psnr_vs_area")) ==
            Approx(-20.0 * std::log10(std::stod(col(row, "rmse_vs_area")))).epsilon(1e-4));
    const std::string method = col(row, "method");
    if (!col(row, "equal_time_of").empty()) {
      REQUIRE(method == "area:" + col(row, "light_samples"));
      ++equal_time_rows;
      continue;
    }
    ++rows;
    methods.insert(method);
    // rt rendered before each repetition of every other row: with one
    // repetition, the ratio is this row's time over that rt's.
    if (method == "rt") {
      REQUIRE(col(row, "rt_beside_s").empty());
      REQUIRE(col(row, "over_rt_beside_ratio").empty());
    } else {
      INFO(method);
      REQUIRE(std::stod(col(row, "rt_beside_s")) > 0.0);
      REQUIRE(std::stod(col(row, "over_rt_beside_ratio")) ==
              Approx(std::stod(col(row, "total_s")) / std::stod(col(row, "rt_beside_s")))
                  .epsilon(1e-4));
    }
    if (method.rfind("area:", 0) == 0) {
      REQUIRE(method == "area:" + col(row, "light_samples"));
      REQUIRE(col(row, "h").empty());
      REQUIRE(col(row, "leak").empty());
      REQUIRE(std::stod(col(row, "rt_rmse")) > 0.0);  // soft shadows: not rt's image
      continue;
    }
    if (method == "rt") {
      REQUIRE(std::stod(col(row, "rt_rmse")) == 0.0);
      REQUIRE(std::stod(col(row, "leak")) == 0.0);
      REQUIRE(std::stod(col(row, "leak_3d")) == 0.0);
      REQUIRE(col(row, "h").empty());
    } else {
      REQUIRE(col(row, "h") == "2");
      REQUIRE(col(row, "r_over_h") == "2.1");
      REQUIRE(std::stoull(col(row, "nodes_touched")) > 0);
      REQUIRE(std::stoull(col(row, "segment_tests")) > 0);
      // One repetition: each ratio is its stage's time over its replay
      // (--penumbra light has no fill stage: its nodes are made in shade).
      const bool light = method.size() > 6 && method.substr(method.size() - 6) == ":light";
      if (light) REQUIRE(col(row, "fill_ratio").empty());
      for (const char* stage : {"lightmesh_fill", "shade"}) {
        const std::string s = stage, e = s == "shade" ? "shade" : "fill";
        if (light && e == "fill") continue;
        INFO(stage);
        REQUIRE(std::stod(col(row, e + "_ratio")) ==
                Approx(std::stod(col(row, s + "_s")) / std::stod(col(row, e + "_embree_s")))
                    .epsilon(1e-3));
      }
      // LMM softens shadows: it differs from RT, but a leak pixel is one of
      // the pixels off by more than 1/255, so leak <= that share.
      REQUIRE(std::stod(col(row, "rt_rmse")) > 0.0);
      REQUIRE(std::stod(col(row, "leak")) <= std::stod(col(row, "rt_frac_over_1_255")));
      REQUIRE(std::stod(col(row, "leak_3d")) <= std::stod(col(row, "rt_frac_over_1_255")));
    }
    if (col(row, "method") == "lmm+embree") REQUIRE(std::stod(col(row, "embree_rmse")) == 0.0);
  }
  std::set<std::string> expected{"rt", "area:4", "area:16", "area:64", "lmm+embree:light"};
  for (const std::string& m : usable) expected.insert("lmm+" + m);
  REQUIRE(methods == expected);
  REQUIRE(rows == expected.size());
  REQUIRE(equal_time_rows == usable.size() + 1);  // one per lmm row, lmm+embree:light too
  REQUIRE_THAT(err, Contains("area reference (256 samples) rendered"));

  const std::string html = read_text(d / "out" / "index.html");
  REQUIRE_THAT(html, Contains("src=\"images/gazebo_256_rt.png\"") &&
                         Contains("images/heat_rt_gazebo_256_h2_r2.1_lmm-embree.png"));
  for (const char* img : {"heat_rt_gazebo_256_h2_r2.1_lmm-embree.png",
                          "leak_gazebo_256_h2_r2.1_lmm-embree.png", "gazebo_256_rt.png"})
    REQUIRE(fs::file_size(d / "out" / "images" / img) > 0);
  const std::string md = read_text(d / "out" / "results.md");
  REQUIRE_THAT(md, Contains("| scene | image | h | r/h | RT | LMM | LMM paper |"));
  REQUIRE_THAT(md, Contains("### Equal time: LMM against sampling the light"));
  REQUIRE_THAT(read_text(d / "out" / "plot.gp"), Contains("pareto_area.dat"));
}

TEST_CASE("cli: lmm bench refuses a missing module or scene by name", "[bench][cli]") {
  TempDir d("benchbad");
  std::string err;
  REQUIRE(run_lmm(fmt::format("bench --quick --methods lmm+nosuch --out {}", d.path.string()),
                  &err) == 1);
  REQUIRE_THAT(err, Contains("no module named \"nosuch\""));
  REQUIRE(run_lmm(fmt::format("bench --quick --scenes nowhere --out {}", d.path.string()), &err) ==
          1);
  REQUIRE_THAT(err, Contains("nowhere.json") && Contains("does not exist"));
  // A folder or reference given empty is refused, not read as the current
  // folder (--out "" wrote the report there) or the default.
  for (const char* opt : {"--out", "--cache-dir", "--scenes-dir", "--reference"}) {
    INFO(opt);
    REQUIRE(run_lmm(fmt::format("bench --quick {} ''", opt), &err) != 0);
    REQUIRE_THAT(err, Contains(std::string(opt) + ": is empty; give"));
  }
}

TEST_CASE("cli: lmm bench with a cache folder it cannot use stops before the first render",
          "[bench][cli][errors]") {
  TempDir d("benchcache");
  write_text(d / "file", "not a folder");
  const fs::path bad = d / "file" / "cache";
  std::string err;
  REQUIRE(run_lmm(fmt::format("bench --quick --out {} --cache-dir {}", (d / "out").string(),
                              bad.string()),
                  &err) == 1);
  CHECK_THAT(err,
             Contains("--cache-dir " + bad.string() + ": cannot keep the area references in") &&
                 Contains("give a writable folder with --cache-dir"));
  CHECK_FALSE(fs::exists(d / "out"));  // no image of the rt row was written first
  // The variable it came from is named when no option was given.
  const char* prior = std::getenv("LMM_CACHE_DIR");
  const std::string keep = prior ? prior : "";
  ::setenv("LMM_CACHE_DIR", bad.c_str(), 1);
  const int rc = run_lmm(fmt::format("bench --quick --out {}", (d / "out").string()), &err);
  if (prior)
    ::setenv("LMM_CACHE_DIR", keep.c_str(), 1);
  else
    ::unsetenv("LMM_CACHE_DIR");
  REQUIRE(rc == 1);
  CHECK_THAT(err, Contains("LMM_CACHE_DIR=" + bad.string() + ": cannot keep the area references"));
  CHECK_FALSE(fs::exists(d / "out"));
}

TEST_CASE("bench: the area reference is cached by scene content, size, radii and samples",
          "[bench][cli][area]") {
  Scene s = load_scene(fs::path(LMM_SCENES_DIR) / "default.json");
  s.camera.width = s.camera.height = 32;
  const std::string key = bench::reference_key(s, 16);
  REQUIRE(bench::reference_key(s, 16) == key);
  REQUIRE(bench::reference_key(s, 64) != key);
  Scene t = s;
  t.lights[1].radius *= 1.5f;
  REQUIRE(bench::reference_key(t, 16) != key);
  t = s;
  t.camera.width = 33;
  REQUIRE(bench::reference_key(t, 16) != key);
  t = s;
  t.objects[2].positions[0].y += 1e-3f;
  REQUIRE(bench::reference_key(t, 16) != key);

  TempDir d("bench_cache");
  const std::string args = fmt::format(
      "bench --scenes default --sizes 32 --h 2 --r-over-h 2.1 --methods rt --node-samples 0 "
      "--reference area:16 --out {} --cache-dir {}",
      (d / "out").string(), (d / "cache").string());
  std::string err;
  REQUIRE(run_lmm(args, &err) == 0);
  REQUIRE_THAT(err, Contains("area reference (16 samples) rendered"));
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(d / "cache" / "references"))
    entries += e.path().extension() == ".pfm";
  REQUIRE(entries == 1);
  REQUIRE(run_lmm(args, &err) == 0);
  REQUIRE_THAT(err, Contains("area reference (16 samples) read from"));
  REQUIRE(run_lmm(args + " --no-cache", &err) == 0);
  REQUIRE_THAT(err, Contains("area reference (16 samples) rendered"));
  std::string bad = args;
  bad.replace(bad.find("area:16"), 7, "area:0");
  REQUIRE(run_lmm(bad, &err) != 0);
  REQUIRE_THAT(err, Contains("--reference area:0") && Contains("1 to"));
}

// `lmm bench` on MPI ranks (bench_mpi.h): the matrix of cells, the deals,
// the results as bytes, and rank 0's report loop fed by the ranks' results.
#include "tools/bench/bench_mpi.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>

#include "core/error.h"
#include "pipeline/area_light.h"
#include "pipeline/peers.h"
#include "pipeline/render.h"
#include "tools/mpi/mpi_peers.h"

namespace lmm::bench {

namespace fs = std::filesystem;

namespace {

// ---- bytes: a rank's results travel as byte strings (pipeline/peers.h)

struct Out {
  std::string b;
  template <class T>
  void pod(const T& v) {
    b.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void str(const std::string& s) {
    pod(uint64_t(s.size()));
    b += s;
  }
  void dbl(const std::vector<double>& v) {
    pod(uint64_t(v.size()));
    b.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
};

struct In {
  const std::string& b;
  size_t at = 0;
  void need(size_t n) const {
    if (b.size() - at < n)
      throw std::runtime_error("lmm bench (MPI): a rank's result arrived truncated");
  }
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  std::string str() {
    const auto n = size_t(pod<uint64_t>());
    need(n);
    std::string s(b.data() + at, n);
    at += n;
    return s;
  }
  std::vector<double> dbl() {
    const auto n = size_t(pod<uint64_t>());
    need(n * sizeof(double));
    std::vector<double> v(n);
    std::memcpy(v.data(), b.data() + at, n * sizeof(double));
    at += n * sizeof(double);
    return v;
  }
};

void put_image(Out& o, const Image& img) {
  o.pod(int32_t(img.width)), o.pod(int32_t(img.height));
  o.b.append(reinterpret_cast<const char*>(img.rgb.data()), img.rgb.size() * sizeof(float));
}
Image get_image(In& in) {
  const int w = in.pod<int32_t>(), h = in.pod<int32_t>();
  Image img = Image::uninitialized(w, h);
  in.need(img.rgb.size() * sizeof(float));
  std::memcpy(img.rgb.data(), in.b.data() + in.at, img.rgb.size() * sizeof(float));
  in.at += img.rgb.size() * sizeof(float);
  return img;
}

// One repetition's Run (render_run with repeat 1); `first`: with its
// statistics and node disagreement (the row's come from its first).
void put_run(Out& o, const Run& r, bool first) {
  o.dbl(r.total_s), o.dbl(r.render_s), o.dbl(r.rt_beside_s);
  o.pod(uint64_t(r.stages.size()));
  for (const auto& [name, v] : r.stages) o.str(name), o.dbl(v);
  o.dbl(r.fill_embree_s), o.dbl(r.shade_embree_s), o.dbl(r.fill_ratio), o.dbl(r.shade_ratio);
  o.pod(uint64_t(r.peak_rss));
  o.pod(uint8_t(first));
  if (!first) return;
  const RenderStats& s = r.stats;
  o.pod(uint64_t(s.stages.size()));
  for (const auto& [name, v] : s.stages) o.str(name), o.pod(v);
  o.pod(s.rays);
  o.pod(uint64_t(s.triangles)), o.pod(uint64_t(s.dropped_degenerate));
  o.pod(s.render_s), o.pod(int32_t(s.threads));
  const std::vector<uint8_t> extra = nlohmann::json::to_msgpack(s.extra);  // doubles exact
  o.str(std::string(extra.begin(), extra.end()));
  o.pod(uint8_t(r.nodes.has_value()));
  if (r.nodes) o.pod(uint64_t(r.nodes->samples)), o.pod(uint64_t(r.nodes->differ));
}
// Adds one repetition to `r` (the row's first fills it).
void get_run(In& in, Run& r) {
  for (std::vector<double>* v : {&r.total_s, &r.render_s, &r.rt_beside_s}) {
    const std::vector<double> x = in.dbl();
    v->insert(v->end(), x.begin(), x.end());
  }
  const auto stages = size_t(in.pod<uint64_t>());
  for (size_t i = 0; i < stages; ++i) {
    const std::string name = in.str();
    const std::vector<double> x = in.dbl();
    auto it = std::find_if(r.stages.begin(), r.stages.end(),
                           [&](const auto& st) { return st.first == name; });
    if (it == r.stages.end()) {
      r.stages.push_back({name, {}});
      it = r.stages.end() - 1;
    }
    it->second.insert(it->second.end(), x.begin(), x.end());
  }
  for (std::vector<double>* v :
       {&r.fill_embree_s, &r.shade_embree_s, &r.fill_ratio, &r.shade_ratio}) {
    const std::vector<double> x = in.dbl();
    v->insert(v->end(), x.begin(), x.end());
  }
  r.peak_rss = std::max(r.peak_rss, size_t(in.pod<uint64_t>()));
  if (!in.pod<uint8_t>()) return;
  RenderStats& s = r.stats;
  const auto n = size_t(in.pod<uint64_t>());
  for (size_t i = 0; i < n; ++i) {
    std::string name = in.str();
    s.stages.emplace_back(std::move(name), in.pod<double>());
  }
  s.rays = in.pod<RayCounters>();
  s.triangles = size_t(in.pod<uint64_t>()), s.dropped_degenerate = size_t(in.pod<uint64_t>());
  s.render_s = in.pod<double>(), s.threads = in.pod<int32_t>();
  const std::string extra = in.str();
  s.extra = nlohmann::json::from_msgpack(extra.begin(), extra.end());
  if (in.pod<uint8_t>()) {
    NodeDisagreement d;
    d.samples = size_t(in.pod<uint64_t>()), d.differ = size_t(in.pod<uint64_t>());
    r.nodes = d;
  }
}

// ---- the matrix

struct Cell {
  bool reference = false;  // an area reference (not cached); else a render of row `row`
  int scene = 0, size = 0;
  int method = -1;  // index into the plan's methods; -1: an area run of `samples`
  int samples = 0;  // references and equal-time runs
  double h = 0, q = 0;
  int rep = 0;
  bool nodes = false;  // also the node disagreement (first repetition of lmm+<not embree>)
  int row = -1;
};

struct Matrix {
  std::vector<Cell> cells;
  std::vector<std::vector<int>> rows;  // the report loop's rows in its order: their cells
  struct EqualTime {
    int row, lmm_row;            // the equal-time row and the lmm row it matches
    std::vector<int> area_rows;  // its scene and size's area rows
  };
  std::vector<EqualTime> equal_time;  // filled by the second deal
  size_t first_deal = 0;              // cells [0, first_deal) are the first deal's
};

std::string ref_key(int scene, int size, int samples) {
  return fmt::format("{} {} {}", scene, size, samples);
}

// The cells of the report loop (run.cpp's run_in_out, the same order): per
// scene and size rt, the references not cached, the area rows, then per h,
// r/h and lmm method the lmm row and its equal-time row (cells later);
// lmm+MODULE:light rows (no r/h) only with the first r/h.
Matrix make_matrix(const Options& o, const MethodPlan& plan, const std::set<std::string>& cached) {
  Matrix mx;
  std::vector<int> area_methods, lmm_methods;
  for (size_t k = 1; k < plan.methods.size(); ++k)
    (plan.methods[k].samples ? area_methods : lmm_methods).push_back(int(k));
  const bool equal_time = o.equal_time && area_methods.size() >= 2;
  auto add_row = [&](Cell c) {
    c.row = int(mx.rows.size());
    mx.rows.emplace_back();
    for (int rep = 0; rep < o.repeat; ++rep) {
      Cell x = c;
      x.rep = rep;
      x.nodes = c.nodes && rep == 0;
      mx.rows.back().push_back(int(mx.cells.size()));
      mx.cells.push_back(x);
    }
    return c.row;
  };
  for (int s = 0; s < int(o.scenes.size()); ++s)
    for (int size : o.sizes) {
      add_row({false, s, size, 0});
      std::vector<int> refs{o.reference_samples};
      if (o.check_reference && 4 * o.reference_samples <= kMaxLightSamples)
        refs.push_back(4 * o.reference_samples);
      for (int n : refs)
        if (!cached.count(ref_key(s, size, n))) mx.cells.push_back({true, s, size, -1, n});
      std::vector<int> area_rows;
      for (int m : area_methods) area_rows.push_back(add_row({false, s, size, m}));
      for (double h : o.h)
        for (double q : o.r_over_h)
          for (size_t k = 0; k < lmm_methods.size(); ++k) {
            const Method& m = plan.methods[size_t(lmm_methods[k])];
            if (m.light && q != o.r_over_h.front()) continue;  // light rows: once per h
            Cell c{false, s, size, lmm_methods[k]};
            c.h = h, c.q = q;
            c.nodes = k > 0 && !m.light;  // the loop's node_disagreement (any --node-samples)
            const int lmm_row = add_row(c);
            if (!equal_time) continue;
            mx.equal_time.push_back({int(mx.rows.size()), lmm_row, area_rows});
            mx.rows.emplace_back();
          }
    }
  mx.first_deal = mx.cells.size();
  return mx;
}

std::string cell_name(const Options& o, const MethodPlan& plan, const Cell& c) {
  std::string s = fmt::format("{} {}² ", o.scenes[size_t(c.scene)], c.size);
  if (c.reference) return s + fmt::format("area reference ({} samples)", c.samples);
  if (c.method < 0) return s + fmt::format("area:{} (equal time) rep {}", c.samples, c.rep + 1);
  const Method& m = plan.methods[size_t(c.method)];
  if (!m.module.empty()) s += fmt::format("h={:g} r/h={:g} ", c.h, c.q);
  return s + fmt::format("{} rep {}", m.name, c.rep + 1);
}

// ---- the ranks' work

struct Worker {
  const Options& o;
  const MethodPlan& plan;
  std::vector<Scene>& scenes;
  Peers& peers;
  std::map<int, std::string> results;  // cell -> its result, until rank 0 fetches it

  void deal(const Matrix& mx, size_t begin, size_t end) {
    // Longest first: the references, then the rest in the report's order.
    std::vector<int> order;
    for (size_t i = begin; i < end; ++i)
      if (mx.cells[i].reference) order.push_back(int(i));
    for (size_t i = begin; i < end; ++i)
      if (!mx.cells[i].reference) order.push_back(int(i));
    peers.start_deal();
    int64_t b = 0, e = 0;
    while (peers.next(int64_t(order.size()), 1, &b, &e))
      for (int64_t p = b; p < e; ++p) run_cell(mx, order[size_t(p)]);
  }

  void run_cell(const Matrix& mx, int index) {
    const Cell& c = mx.cells[size_t(index)];
    Scene& scene = scenes[size_t(c.scene)];
    scene.camera.width = scene.camera.height = c.size;
    Out out;
    const auto t0 = std::chrono::steady_clock::now();
    if (c.reference) {
      double seconds = 0;
      const Image img = render_reference(scene, c.samples, o.threads, &seconds);
      out.pod(seconds);
      put_image(out, img);
    } else {
      const Method m = c.method >= 0 ? plan.methods[size_t(c.method)]
                                     : Method{fmt::format("area:{}", c.samples), "", {}, c.samples};
      Options one = o;
      one.repeat = 1;
      Image img;
      Run r = render_run(scene, o.scenes[size_t(c.scene)], m, c.h, c.q, one, img);
      if (c.nodes)
        r.nodes = node_disagreement(scene, m.info, plan.methods[1].info, c.h, c.q, o.threads,
                                    o.node_samples);
      put_run(out, r, c.rep == 0);
      if (c.rep == 0) put_image(out, img);
    }
    results[index] = std::move(out.b);
    fmt::print(stderr, "bench: rank {}/{}: {}: {:.3f} s\n", peers.rank(), peers.size(),
               cell_name(o, plan, c),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }

  // Collective: the listed cells' results, on rank 0 (each from the rank
  // that has it; empty elsewhere).
  std::map<int, std::string> fetch(const std::vector<int>& cells) {
    std::string mine;
    for (int c : cells) {
      auto it = results.find(c);
      if (it == results.end()) continue;
      Out entry;
      entry.pod(int32_t(c));
      entry.str(it->second);
      mine += entry.b;
      results.erase(it);
    }
    std::map<int, std::string> got;
    for (const std::string& part : peers.gather(mine)) {
      In in{part};
      while (in.at < part.size()) {
        const int c = in.pod<int32_t>();
        got[c] = in.str();
      }
    }
    return got;
  }

  // Ranks but 0: hand results to rank 0 when it asks, until it says done.
  void serve() {
    for (;;) {
      const std::string req = peers.broadcast("");
      if (req.empty()) return;
      std::vector<int> cells(req.size() / sizeof(int32_t));
      std::memcpy(cells.data(), req.data(), cells.size() * sizeof(int32_t));
      (void)fetch(cells);
    }
  }
  // Rank 0: asks every rank for the listed cells.
  std::map<int, std::string> ask(const std::vector<int>& cells) {
    std::string req(cells.size() * sizeof(int32_t), '\0');
    std::memcpy(req.data(), cells.data(), req.size());
    (void)peers.broadcast(req);
    std::map<int, std::string> got = fetch(cells);
    for (int c : cells)
      if (!got.count(c))
        throw std::runtime_error(
            fmt::format("lmm bench (MPI): no rank has the result of cell {}", c));
    return got;
  }
};

// Rank 0's report loop fed with the ranks' results (bench_mpi.h).
class Fetched final : public Renders {
 public:
  Fetched(Worker& w, const Matrix& mx, const std::set<std::string>& cached,
          std::vector<std::string> notes)
      : w_(w), mx_(mx), cached_(cached), notes_(std::move(notes)) {}

  Run run(Scene& scene, const std::string& scene_name, const Method& m, double h, double q,
          const Options& o, Image& image) override {
    if (next_row_ >= mx_.rows.size())
      throw std::logic_error(
          fmt::format("lmm bench (MPI): the report asks for more rows than the ranks rendered "
                      "({}; next {} {}² {})",
                      mx_.rows.size(), scene_name, scene.camera.width, m.name));
    const std::vector<int>& cells = mx_.rows[next_row_++];
    const Cell& c = mx_.cells[size_t(cells.front())];
    const std::string want =
        fmt::format("{} {}² {} h={:g} r/h={:g}", scene_name, scene.camera.width, m.name, h, q);
    const std::string have = fmt::format(
        "{} {}² {} h={:g} r/h={:g}", o.scenes[size_t(c.scene)], c.size,
        c.method >= 0 ? w_.plan.methods[size_t(c.method)].name : fmt::format("area:{}", c.samples),
        c.h, c.q);
    if (want != have)
      throw std::logic_error(
          fmt::format("lmm bench (MPI): the report's row {} is {}, the ranks rendered {} "
                      "(tools/bench/bench_mpi.cpp's matrix and run.cpp's loop differ)",
                      next_row_ - 1, want, have));
    const std::map<int, std::string> got = w_.ask(cells);
    Run r = named_run(scene_name, scene.camera.width, m, h, q);
    for (int cell : cells) {
      In in{got.at(cell)};
      get_run(in, r);
      if (cell == cells.front()) image = get_image(in);
    }
    nodes_ = r.nodes;
    nodes_of_ = fmt::format("{} {:g} {:g}", m.name, h, q);
    return r;
  }

  Reference reference(const Scene& scene, const std::string& scene_name, int samples,
                      const Options& o) override {
    const int s = int(std::find(o.scenes.begin(), o.scenes.end(), scene_name) - o.scenes.begin());
    if (cached_.count(ref_key(s, scene.camera.width, samples)))
      return area_reference(scene, scene_name, samples, o);  // read from the cache
    int cell = -1;
    for (size_t i = 0; i < mx_.cells.size(); ++i) {
      const Cell& c = mx_.cells[i];
      if (c.reference && c.scene == s && c.size == scene.camera.width && c.samples == samples)
        cell = int(i);
    }
    if (cell < 0)
      throw std::logic_error(
          fmt::format("lmm bench (MPI): no rank rendered the reference of {} {}² "
                      "({} samples)",
                      scene_name, scene.camera.width, samples));
    const std::map<int, std::string> got = w_.ask({cell});
    In in{got.at(cell)};
    Reference ref;
    ref.seconds = in.pod<double>();
    ref.image = get_image(in);
    ref.file = reference_file(scene, scene_name, samples, o);
    store_reference(ref.image, ref.file, o);  // rank 0 alone writes the cache
    return ref;
  }

  NodeDisagreement nodes(const std::string& method, double h, double q) override {
    if (!nodes_ || nodes_of_ != fmt::format("{} {:g} {:g}", method, h, q))
      throw std::logic_error(
          fmt::format("lmm bench (MPI): the ranks computed no node disagreement for {} h={:g} "
                      "r/h={:g}",
                      method, h, q));
    return *nodes_;
  }

  std::vector<std::string> notes() const override { return notes_; }

 private:
  Worker& w_;
  const Matrix& mx_;
  const std::set<std::string>& cached_;
  std::vector<std::string> notes_;
  size_t next_row_ = 0;
  std::optional<NodeDisagreement> nodes_;
  std::string nodes_of_;
};

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += x + "\n";
  return s;
}
std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> v;
  size_t at = 0;
  while (at < s.size()) {
    const size_t e = s.find('\n', at);
    v.push_back(s.substr(at, e - at));
    at = e + 1;
  }
  return v;
}

// What every rank must agree on, a line each: the matrix and how each cell
// is rendered and measured (not where the report and the cache go, nor how
// the report looks: rank 0 alone writes them).
std::string bench_settings(const Options& o) {
  return fmt::format(
      "--scenes={}\n--sizes={}\n--h={}\n--r-over-h={}\n--methods={}\n--reference=area:{}\n"
      "--no-cache={}\n--no-equal-time={}\n--check-reference={}\n--repeat={}\n"
      "--no-rt-beside={}\n--threads={}\n--node-samples={}\n--aa={}\n--aa-threshold={}\n"
      "--quick={}\n",
      fmt::join(o.scenes, ","), fmt::join(o.sizes, ","), fmt::join(o.h, ","),
      fmt::join(o.r_over_h, ","), fmt::join(o.methods, ","), o.reference_samples, o.no_cache,
      !o.equal_time, o.check_reference, o.repeat, !o.rt_beside, o.threads, o.node_samples, o.aa,
      o.aa_threshold, o.quick);
}

}  // namespace

int run_mpi(const Options& o) {
  Peers& peers = *o.peers;
  const bool lead = peers.rank() == 0;
  // Ranks given other options would render other cells into one report.
  check_same_settings(peers, bench_settings(o));

  // Every rank plans as rank 0 does (the same options, its own modules) and
  // must get rank 0's methods: a module unusable on a rank stops the job
  // with the probe's reason (plan_methods' error, or its notes).
  ModuleRegistry reg(ModuleRegistry::default_search_path());
  const MethodPlan plan = plan_methods(o, reg);
  std::vector<std::string> names;
  for (const Method& m : plan.methods) names.push_back(m.name);
  const std::string lead_names = peers.broadcast(join(names));
  if (lead_names != join(names)) {
    std::string why;
    for (const std::string& n : plan.notes) why += "; " + n;
    auto list = [](std::vector<std::string> v) {
      std::string s;
      for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
      return s;
    };
    throw InputError(fmt::format(
        "the methods this process (rank {} of {}, host {}) can run differ from rank 0's: rank 0 "
        "runs {}, this one {}{}",
        peers.rank(), peers.size(), peers.host(), list(lines(lead_names)), list(names), why));
  }

  // Every rank loads every scene (a cell may be any), checked against rank 0's.
  const fs::path dir = scenes_dir(o);
  std::vector<Scene> scenes;
  for (const std::string& s : o.scenes) {
    const fs::path file = dir / (s + ".json");
    if (!fs::exists(file))
      throw InputError(fmt::format(
          "--scenes {}: {} does not exist; build first (the benchmark scenes are generated at "
          "build time) or pass --scenes-dir",
          s, file.string()));
    scenes.push_back(load_scene(file));
    scenes.back().render.aa = o.aa, scenes.back().render.aa_threshold = o.aa_threshold;
  }
  for (const Scene& s : scenes) check_same_scene(peers, s);

  // Rank 0: --out can be made (and is removed again if it was not there:
  // a job that fails later leaves nothing), and which references are cached.
  std::string cached_text;
  if (lead) {
    check_cache_dir(o);  // rank 0 alone writes the cache
    const bool had_out = fs::exists(o.out);
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec)
      throw InputError(
          fmt::format("--out {}: cannot create the folder: {}", o.out.string(), ec.message()));
    if (!had_out) fs::remove(o.out, ec);
    std::vector<std::string> v;
    for (size_t s = 0; s < scenes.size(); ++s)
      for (int size : o.sizes) {
        Scene sc = scenes[s];
        sc.camera.width = sc.camera.height = size;
        for (int n : {o.reference_samples, 4 * o.reference_samples}) {
          if (n > kMaxLightSamples || (n != o.reference_samples && !o.check_reference)) continue;
          if (cached_reference(sc, reference_file(sc, o.scenes[s], n, o), o))
            v.push_back(ref_key(int(s), size, n));
        }
      }
    cached_text = join(v);
  }
  const std::vector<std::string> cached_list = lines(peers.broadcast(cached_text));
  const std::set<std::string> cached(cached_list.begin(), cached_list.end());

  // Hosts, for the report and the warning about shared cores.
  const std::vector<std::string> hosts = peers.all_gather(peers.host());
  std::map<std::string, int> per_host;
  for (const std::string& h : hosts) ++per_host[h];
  std::string where;
  for (const auto& [h, n] : per_host)
    where += fmt::format("{}{} ({} rank{})", where.empty() ? "" : ", ", h, n, n > 1 ? "s" : "");
  const bool shared =
      std::any_of(per_host.begin(), per_host.end(), [](const auto& x) { return x.second > 1; });
  if (lead && shared && o.threads == 0)
    fmt::print(stderr,
               "bench: warning: several ranks share a host and each uses all its cores (no "
               "--threads): cells that run at once slow each other down; run one rank per node "
               "or pass --threads (cores / ranks per node) with --bind-to core (docs/mpi.md)\n");

  // Untimed warm-up (as one process's first render), then the first deal.
  {
    Scene w = scenes.front();
    w.camera.width = w.camera.height = 64;
    w.render.method = "rt";
    RenderOptions ro;
    ro.threads = o.threads;
    (void)render(w, ro);
  }
  Matrix mx = make_matrix(o, plan, cached);
  Worker worker{o, plan, scenes, peers, {}};
  worker.deal(mx, 0, mx.first_deal);

  // The equal-time runs' sample counts, from the first deal's times (rank
  // 0 computes them as the report loop will: equal_time_method).
  if (!mx.equal_time.empty()) {
    std::string mine_times;
    for (const auto& [cell, bytes] : worker.results) {
      if (mx.cells[size_t(cell)].reference) continue;
      In in{bytes};
      Out t;
      t.pod(int32_t(cell));
      t.dbl(in.dbl());
      mine_times += t.b;
    }
    std::string counts;
    const std::vector<std::string> all = peers.gather(mine_times);
    if (lead) {
      std::map<int, double> time_of;  // cell -> its total_s
      for (const std::string& part : all) {
        In in{part};
        while (in.at < part.size()) {
          const int c = in.pod<int32_t>();
          const std::vector<double> t = in.dbl();
          time_of[c] = t.at(0);
        }
      }
      auto row_run = [&](int row) {
        Run r;
        const Cell& c = mx.cells[size_t(mx.rows[size_t(row)].front())];
        r.samples = plan.methods[size_t(c.method)].samples;
        for (int cell : mx.rows[size_t(row)]) r.total_s.push_back(time_of.at(cell));
        return r;
      };
      Out n;
      for (const Matrix::EqualTime& e : mx.equal_time) {
        std::vector<Run> area_rows;
        for (int row : e.area_rows) area_rows.push_back(row_run(row));
        n.pod(int32_t(equal_time_method(area_rows, row_run(e.lmm_row).median_total()).samples));
      }
      counts = n.b;
    }
    counts = peers.broadcast(counts);
    In in{counts};
    for (const Matrix::EqualTime& e : mx.equal_time) {
      const Cell& lmm = mx.cells[size_t(mx.rows[size_t(e.lmm_row)].front())];
      const int samples = in.pod<int32_t>();
      for (int rep = 0; rep < o.repeat; ++rep) {
        Cell c{false, lmm.scene, lmm.size, -1, samples};
        c.rep = rep, c.row = e.row;
        mx.rows[size_t(e.row)].push_back(int(mx.cells.size()));
        mx.cells.push_back(c);
      }
    }
    worker.deal(mx, mx.first_deal, mx.cells.size());
  }

  // The report: rank 0 runs the one-process loop on the results; the other
  // ranks hand theirs over when asked.
  if (!lead) {
    worker.serve();
    return 0;
  }
  Fetched from(
      worker, mx, cached,
      {fmt::format("MPI: {} ranks on {}; each cell (one repetition of one row, or one "
                   "area reference) ran on one rank alone, {}",
                   peers.size(), where,
                   o.threads ? fmt::format("{} thread{}", o.threads, o.threads > 1 ? "s" : "")
                             : std::string("all its host's cores"))});
  const int rc = run_in_out(o, &from);
  (void)peers.broadcast("");  // done: the others stop serving
  return rc;
}

}  // namespace lmm::bench

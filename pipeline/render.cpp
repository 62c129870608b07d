// The render driver (see render.h): builds the BVH, runs camera.depth then
// shade, times every stage, and sums the per-thread ray counters.
#include "pipeline/render.h"

#include <fmt/format.h>
#include <tbb/combinable.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <thread>

#include "core/embree/embree_kernel.h"
#include "core/error.h"
#include "core/input_limits.h"
#include "core/ray_offset.h"
#include "pipeline/antialias.h"
#include "pipeline/area_light.h"
#include "pipeline/camera_depth.h"
#include "pipeline/camera_rays.h"
#include "pipeline/host_rays.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/local_terms.h"
#include "pipeline/memory_estimate.h"
#include "pipeline/module_registry.h"
#include "pipeline/peers.h"
#include "pipeline/penumbra.h"
#include "pipeline/shade_block.h"
#include "pipeline/shade_points.h"
#include "pipeline/tiles.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"

namespace lmm {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs `work` while a watcher thread reports progress of `done` out of `total`.
template <class Work>
void with_progress(const RenderOptions& opt, const char* stage, int total, std::atomic<int>& done,
                   Work&& work) {
  if (!opt.progress) {
    work();
    return;
  }
  std::atomic<bool> finished{false};
  std::thread watcher([&] {
    while (!finished.load()) {
      opt.progress(stage, double(done.load()) / total);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  try {
    work();
  } catch (...) {
    finished = true;
    watcher.join();
    throw;
  }
  finished = true;
  watcher.join();
  opt.progress(stage, 1.0);
}

// Stage shade, method lmm, on a whole 4x4 block none of whose hits spawns a
// ray (the common case): the points in structure-of-arrays form straight from
// the hit buffer (a block's 16 slots follow each other), the lights they need,
// S_l from the stored sets (LightMeshMethod::primary_block) and the local
// terms as vector code. The same operations as the general path below, so
// the same bits. false, having written nothing, where that path is needed.
bool shade_block_fast(const Tracer& tracer, const LightMeshMethod& lmm, const HitBuffer& hits,
                      const Tile& b, Image& image, uint16_t* need, float* S) {
  const size_t slot0 = hits.index(b.x0, b.y0);
  const HitSurface* s = &hits.surfaces[slot0];
  const ObjectShading* table = tracer.shading();
  BlockPoints pts;
  pts.n = 16;
  unsigned hit = 0, lit = 0;
  for (int k = 0; k < 16; ++k) {
    if (s[k].hit()) {
      const ObjectShading& o = table[s[k].object];
      if (o.spawns) return false;
      hit |= 1u << k, lit |= unsigned(o.lit) << k;
      pts.px[k] = s[k].p.x, pts.py[k] = s[k].p.y, pts.pz[k] = s[k].p.z;
      pts.nx[k] = s[k].n.x, pts.ny[k] = s[k].n.y, pts.nz[k] = s[k].n.z;
      pts.object[k] = s[k].object;
    } else {
      pts.px[k] = pts.py[k] = pts.pz[k] = pts.nx[k] = pts.ny[k] = pts.nz[k] = 0.0f;
      pts.object[k] = 0;
    }
  }
  lights_needed_soa(tracer, pts, uint16_t(lit), need);
  if (!lmm.primary_block(pts, slot0, need, S)) return false;
  glm::vec3 color[16];
  local_terms_soa(tracer, pts, need, S, color);
  if (hit != 0xFFFFu) {
    const glm::vec3 bg = tracer.scene().background;
    for (int k = 0; k < 16; ++k)
      if (!((hit >> k) & 1u)) color[k] = bg;
  }
  for (int r = 0; r < 4; ++r)  // a row of the block: 4 pixels, 48 contiguous bytes
    std::memcpy(&image.rgb[(size_t(b.y0 + r) * image.width + b.x0) * 3], &color[4 * r],
                4 * sizeof(glm::vec3));
  return true;
}

// Stage shade on one tile, 4x4 pixel blocks at a time: S_l of a block's
// primary hits together (rt: 16-wide shadow-ray packets per light; lmm: the
// block's node values fetched once), then each pixel shaded with its S_l.
// rt traces reflection and refraction depth first, pixel by pixel; lmm
// breadth first over the block (shade_block.h), its hits' S_l batched.
void shade_tile(const Tracer& tracer, const LightMeshMethod* lmm, const Scene& scene,
                const CameraRays& cam, const HitBuffer& hits, const Tile& t, Image& image,
                RayCounters& rc) {
  const size_t nl = scene.lights.size();
  std::vector<uint8_t> need(16 * nl);
  std::vector<uint16_t> fast_need(nl);
  std::vector<float> fast_S(16 * nl);
  SurfacePoint sp[16];
  glm::vec3 dir[16];
  int px[16], py[16];
  for_each_block(t, [&](const Tile& b) {
    if (lmm && b.x1 - b.x0 == 4 && b.y1 - b.y0 == 4 &&
        shade_block_fast(tracer, *lmm, hits, b, image, fast_need.data(), fast_S.data()))
      return;
    int n = 0;
    for (int y = b.y0; y < b.y1; ++y)
      for (int x = b.x0; x < b.x1; ++x) {
        const size_t slot = hits.index(x, y);
        const HitSurface& s = hits.surfaces[slot];
        if (!s.hit()) {
          image.set(x, y, scene.background);
          continue;
        }
        Tracer::set_surface_point(s, int64_t(slot), sp[n]);
        // The ray's direction only where reflection or refraction needs it.
        dir[n] = tracer.shading()[s.object].spawns ? cam.direction(x, y) : glm::vec3(0.0f);
        tracer.lights_needed(sp[n], &need[n * nl]);
        px[n] = x, py[n] = y;
        ++n;
      }
    if (!n) return;
    glm::vec3 color[16];
    shade_points(tracer, lmm, n, sp, dir, need.data(), color, rc);
    for (int k = 0; k < n; ++k) image.set(px[k], py[k], color[k]);
  });
}

void check_cancel(const RenderOptions& opt) {
  if (opt.cancel && opt.cancel->load()) throw RenderCancelled();
}

}  // namespace

RenderResult render(const Scene& scene, const RenderOptions& opt) {
  RenderResult res;
  RenderStats& st = res.stats;
  st.triangles = scene.triangle_count();
  st.dropped_degenerate = scene.dropped_degenerate;
  const int threads = opt.threads > 0 ? opt.threads : int(std::thread::hardware_concurrency());
  st.threads = threads;
  const int W = scene.camera.width, H = scene.camera.height;
  const int ntiles = tile_count(W, H);
  const bool lmm = scene.render.method == "lmm";
  const bool area = scene.render.method == "area";
  const bool sized = lmm && scene.render.lightmesh.penumbra == "light";

  // Everything that can be refused is checked before any work is done.
  std::optional<LightMeshGrid> grid;
  std::optional<ModuleInfo> module_info, depth_info;
  std::optional<ModuleRegistry> registry_store;
  auto registry = [&]() -> ModuleRegistry& {
    if (!registry_store) {
      registry_store.emplace(opt.module_search.empty() ? ModuleRegistry::default_search_path()
                                                       : opt.module_search);
      const std::string w = unknown_disabled_warning(*registry_store);
      if (!w.empty() && opt.warn) opt.warn(w);
    }
    return *registry_store;
  };
  if (lmm) {
    if (!scene.render.lightmesh.h)
      throw InputError(
          fmt::format("{}: method lmm needs the grid step: set render.lightmesh.h in the "
                      "scene or pass --h",
                      scene.file.string()));
    const double h = *scene.render.lightmesh.h, q = scene.render.lightmesh.r_over_h;
    if (!(q <= kMaxROverH))
      throw InputError(fmt::format(
          "{}: render.lightmesh.r_over_h (--r-over-h) = {:g}: at most {:g}; each shaded point "
          "tests (2 r/h + 1)^3 = {:.3g} candidate nodes at {:g} (the paper uses 2.1 and 3.1)",
          scene.file.string(), q, kMaxROverH, std::pow(std::floor(2 * q) + 1, 3.0), q));
    // --penumbra light: the module's grid is the finest level's (h / 4):
    // narrow penumbrae need finer nodes than h (PenumbraMesh::kFinerLevels).
    grid = sized ? lightmesh_grid_for(scene, h / PenumbraMesh::kFinest, h * q,
                                      opt.h_from + " (--penumbra light: its finest step is h / 4)",
                                      PenumbraMesh::kFinest, opt.origin_from)
                 : lightmesh_grid_for(scene, h, h * q, opt.h_from, 1.0, opt.origin_from);
    module_info = registry().select(scene.render.visibility, opt.visibility_from);
  }
  if (area && (scene.render.light_samples < 1 || scene.render.light_samples > kMaxLightSamples))
    throw InputError(fmt::format("--light-samples {}: use 1 to {}", scene.render.light_samples,
                                 kMaxLightSamples));
  if (area || sized) {
    for (size_t l = 0; l < scene.lights.size(); ++l) {
      const PointLight& light = scene.lights[l];
      if (!(light.radius >= 0.0f) || !std::isfinite(light.radius))
        throw InputError(fmt::format("{}: lights[{}].radius {} is not a finite number >= 0",
                                     scene.file.string(), l, light.radius));
      // The sample points lie within the light's sphere: it must stay where
      // the float kernels can trace (core/input_limits.h).
      const double reach = double(max_abs(light.position)) + light.radius;
      if (!(reach <= kMaxCoordinate))
        throw InputError(fmt::format(
            "{}: lights[{}] with radius {:g} (scene or --light-radius) reaches {:g} from the "
            "origin, beyond the largest coordinate lmm traces (|x| <= {:g}, "
            "docs/input-limits.md); use a smaller radius",
            scene.file.string(), l, light.radius, reach, kMaxCoordinate));
    }
  }
  if (scene.render.camera_depth != "embree") {
    // camera.depth by a module (its name, its alias or a path).
    try {
      depth_info = registry().select(scene.render.camera_depth, opt.camera_depth_from);
    } catch (const InputError& e) {
      throw InputError(fmt::format("{}; or use --camera-depth embree", e.what()));
    }
    if (!(depth_info->capabilities & LMM_CAP_CAMERA_DEPTH))
      throw InputError(
          fmt::format("{} {}: module {} has no camera-depth stage; use --camera-depth embree "
                      "or a module whose capabilities list camera-depth (lmm modules)",
                      opt.camera_depth_from, scene.render.camera_depth, depth_info->name));
  }

  Peers* const peers = opt.peers;

  check_render_memory(scene, grid ? &*grid : nullptr, threads);

  // A distributed render (peers.h): the tiles dealt to this process, in the
  // order it got them, and the fill stage's part.
  std::vector<int> mine;
  FillShare share;
  // More threads than cores are honoured (TBB's pool is otherwise capped
  // at the core count and the arena would run on fewer than asked for).
  std::optional<tbb::global_control> pool;
  if (threads > tbb::info::default_concurrency())
    pool.emplace(tbb::global_control::max_allowed_parallelism, size_t(threads));
  tbb::task_arena arena(threads);
  arena.execute([&] {
    auto t0 = Clock::now();
    std::vector<KernelObject> kobjs = kernel_objects(scene);
    EmbreeKernel es(kobjs, threads);
    st.add_stage("bvh.build", seconds_since(t0));
    check_cancel(opt);

    const HostRays host_rays(es);  // outlives `module`
    std::unique_ptr<VisibilityModule> module;
    Tracer tracer(scene, es);
    std::unique_ptr<LightMeshMethod> method;
    std::unique_ptr<PenumbraMesh> penumbra;
    if (lmm) {
      auto ts = Clock::now();
      module = std::make_unique<VisibilityModule>(
          *module_info, options_with_host_settings(*module_info, opt.module_options, threads));
      module->set_scene(scene, float(grid->h * 1e-4), &*grid, host_rays.table());
      if (sized) {
        penumbra = std::make_unique<PenumbraMesh>(scene, es, *module, *grid);
      } else {
        method = std::make_unique<LightMeshMethod>(scene, tracer, *module, *grid,
                                                   scene.render.lightmesh.r_over_h,
                                                   scene.render.lightmesh.secondary);
        method->set_streams(opt.fill_streams);
        method->set_one_value(opt.one_value);
      }
      st.add_stage("lightmesh.setup", seconds_since(ts));
    }
    std::unique_ptr<AreaLights> area_lights;
    if (area) area_lights = std::make_unique<AreaLights>(scene, scene.render.light_samples);
    const LightVisibility* policy = method     ? static_cast<const LightVisibility*>(method.get())
                                    : penumbra ? static_cast<const LightVisibility*>(penumbra.get())
                                               : area_lights.get();
    Tracer shader(scene, es, policy);
    const CameraRays cam(scene.camera);

    auto render_start = Clock::now();
    std::atomic<int> done{0};
    HitBuffer hits;
    // The deal of a distributed render: camera.depth (unless a module served
    // it for the whole image), then `work`, on each run of tiles it deals.
    double deal_depth_s = 0, deal_work_s = 0;
    auto deal = [&](const std::function<void(const Tile&)>& work) {
      const std::vector<int> order = tile_deal_order(W, H);
      const int64_t chunk = tile_deal_chunk(ntiles, peers->size());
      peers->start_deal();
      int64_t b = 0, e = 0;
      while (peers->next(ntiles, chunk, &b, &e)) {
        check_cancel(opt);
        const auto tc = Clock::now();
        if (!depth_info)
          tbb::parallel_for(b, e, [&](int64_t k) {
            camera_depth_embree_tile(tracer, cam, tile_at(order[size_t(k)], W, H), hits);
          });
        const auto t1 = Clock::now();
        tbb::parallel_for(b, e, [&](int64_t k) { work(tile_at(order[size_t(k)], W, H)); });
        deal_depth_s += std::chrono::duration<double>(t1 - tc).count();
        deal_work_s += seconds_since(t1);
        mine.insert(mine.end(), order.begin() + b, order.begin() + e);
      }
    };
    std::unique_ptr<VisibilityModule> depth_module;  // when not the --visibility module
    if (depth_info) {
      // One context when the same module serves both stages (its scene is there).
      VisibilityModule* dm =
          module && module->info().name == depth_info->name ? module.get() : nullptr;
      if (!dm) {
        depth_module = std::make_unique<VisibilityModule>(*depth_info, "");
        depth_module->set_scene(scene, 0.0f);
        dm = depth_module.get();
      }
      ModuleDepthStats ds;
      with_progress(opt, "camera.depth", 1, done, [&] {
        hits = camera_depth_module(scene, *dm, es, &ds, /*records=*/false);
        done = 1;
      });
      st.extra["camera_depth"] = {{"module", depth_info->name},
                                  {"hits", ds.hits},
                                  {"embree_fallback_rays", ds.fallback},
                                  {"module_s", ds.module_s},
                                  {"rebuild_s", ds.rebuild_s}};
      if (depth_module) st.extra["camera_depth"]["module_stats"] = depth_module->stats();
    } else if (peers) {
      hits.allocate(W, H, /*records=*/false);  // the deal fills this process's tiles
    } else {
      with_progress(opt, "camera.depth", ntiles, done, [&] {
        hits = camera_depth_embree(scene, es, opt.reverse_tile_order, opt.cancel, &done,
                                   /*records=*/false);
      });
    }
    const double depth_s = seconds_since(render_start);
    check_cancel(opt);

    res.image = Image::uninitialized(W, H);  // shade sets every pixel
    tbb::combinable<RayCounters> counters;
    double fill_stage_s = 0, shade_s = 0;
    if (peers && method) {
      // camera.depth and the sets run together, run by run, in fill.
      share.peers = peers;
      share.tiles = deal;
      auto tf = Clock::now();
      method->fill(hits, opt.cancel, nullptr, &share);
      fill_stage_s = seconds_since(tf) - deal_depth_s;
      check_cancel(opt);
      auto ts = Clock::now();
      tbb::parallel_for(size_t(0), mine.size(), [&](size_t k) {
        shade_tile(shader, method.get(), scene, cam, hits, tile_at(mine[k], W, H), res.image,
                   counters.local());
      });
      shade_s = seconds_since(ts);
    } else if (peers) {
      deal([&](const Tile& t) {
        shade_tile(shader, nullptr, scene, cam, hits, t, res.image, counters.local());
      });
      shade_s = deal_work_s;
    }
    st.add_stage("camera.depth", depth_s + deal_depth_s);

    if (method && !peers) {
      auto tf = Clock::now();
      done = 0;
      with_progress(opt, "lightmesh.fill", ntiles, done,
                    [&] { method->fill(hits, opt.cancel, &done); });
      fill_stage_s = seconds_since(tf);
      check_cancel(opt);
    }
    if (method) st.add_stage("lightmesh.fill", fill_stage_s);

    if (!peers) {
      auto t_shade = Clock::now();
      done = 0;
      with_progress(opt, "shade", ntiles, done, [&] {
        for_each_tile(W, H, opt.reverse_tile_order, opt.cancel, &done, [&](const Tile& t) {
          shade_tile(shader, method.get(), scene, cam, hits, t, res.image, counters.local());
        });
      });
      shade_s = seconds_since(t_shade);
    }
    st.add_stage("shade", shade_s);
    check_cancel(opt);
    uint64_t aa_samples = 0, aa_refined = 0;
    if (scene.render.aa > 1) {
      auto ta = Clock::now();
      std::vector<uint32_t> px;
      if (peers) {
        // Every process needs the whole image for the pixels' neighbours,
        // and supersamples the listed pixels of its own tiles.
        for (const std::string& t : peers->all_gather(pack_tiles(res.image, mine)))
          unpack_tiles(t, res.image);
        std::vector<uint8_t> own(size_t(ntiles), 0);
        for (int t : mine) own[size_t(t)] = 1;
        const int tx = (W + kTileSize - 1) / kTileSize;
        for (uint32_t p : aa_pixels(res.image, scene.render.aa_threshold)) {
          const int x = int(p % uint32_t(W)), y = int(p / uint32_t(W));
          if (own[size_t(y / kTileSize) * tx + size_t(x / kTileSize)]) px.push_back(p);
        }
      } else {
        px = aa_pixels(res.image, scene.render.aa_threshold);
      }
      done = 0;
      with_progress(opt, "aa", std::max<int>(int(px.size()), 1), done, [&] {
        aa_samples = supersample(shader, method.get(), cam, scene.background, scene.render.aa,
                                 scene.render.aa_threshold, px, res.image, counters.local(), &done,
                                 opt.cancel, &aa_refined);
      });
      st.add_stage("aa", seconds_since(ta));
      st.extra["aa"] = {{"n", scene.render.aa},  {"threshold", scene.render.aa_threshold},
                        {"pixels", px.size()},   {"refined", aa_refined},
                        {"samples", aa_samples}, {"sub_pixel_hits", "embree"}};
    }
    st.render_s = seconds_since(render_start);
    if (area) {
      nlohmann::json radii = nlohmann::json::array();
      for (const PointLight& l : scene.lights) radii.push_back(l.radius);
      st.extra["area"] = {{"samples", scene.render.light_samples}, {"light_radius", radii}};
    }
    // Statistics of the render itself, before any benchmark replay below.
    if (method || penumbra) {
      nlohmann::json lm = method ? method->stats() : penumbra->stats();
      lm["module_stats"] = module->stats();
      st.extra["lightmesh"] = lm;
    }
    if (opt.after_render) {
      const FinishedRender done_render{
          es, method.get(), hits, threads, W, H, [&](const Tile& t, Image& image) {
            RayCounters rc;
            shade_tile(shader, method.get(), scene, cam, hits, t, image, rc);
          }};
      opt.after_render(done_render, st);
    }
    check_cancel(opt);
    RayCounters sum;
    counters.combine_each([&](const RayCounters& c) { sum += c; });
    sum.primary = uint64_t(W) * H + aa_samples;
    if (peers) {
      uint64_t own = 0;
      for (int t : mine) {
        const Tile tl = tile_at(t, W, H);
        own += uint64_t(tl.x1 - tl.x0) * uint64_t(tl.y1 - tl.y0);
      }
      sum.primary = own + aa_samples;
    }
    st.rays = sum;
  });
  if (peers) {
    // Process 0 gathers the pixels of every process's tiles, and the statistics.
    for (const std::string& t : peers->gather(pack_tiles(res.image, mine)))
      unpack_tiles(t, res.image);
    nlohmann::json rank = {{"tiles", mine.size()}};
    if (lmm)
      rank.update({{"nodes_claimed", share.claimed},
                   {"nodes_claimed_all", share.claimed_all},
                   {"nodes_distinct", share.distinct},
                   {"nodes_computed_in_batches", share.computed}});
    const nlohmann::json merged = merge_stats(*peers, st.to_json(), rank);
    if (peers->rank() == 0) {
      for (auto& [name, sec] : st.stages) sec = merged["stages"][name].get<double>();
      st.render_s = merged["render_s"].get<double>();
      const nlohmann::json& r = merged["rays"];
      st.rays.primary = r["primary"], st.rays.shadow = r["shadow"];
      st.rays.area_shadow = r["area_shadow"], st.rays.reflection = r["reflection"];
      st.rays.refraction = r["refraction"];
      if (merged.contains("lightmesh")) st.extra["lightmesh"] = merged["lightmesh"];
      st.extra["mpi"] = merged["mpi"];
    }
  }
  return res;
}

}  // namespace lmm

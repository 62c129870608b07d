/* Module `embree`: node -> light visibility by Embree rays.
 *
 * Computes, for each query point x and light L, the transmittance along the
 * segment x -> L: 0 when an opaque surface cuts it, else the product of kt of
 * the transparent triangles crossed (an occlusion filter records them as the
 * ray passes; each counts once, multiplied in a fixed order, so a node's value
 * does not depend on the packet it went in). Rays go in 16-wide packets
 * (rtcOccluded16) over the batch in the order given; the host sends nodes
 * brick by brick, so neighbouring rays are coherent.
 *
 * Where the host offers its own rays over the same objects (ABI 1.5,
 * lmm_host_rays: the render's BVH), the module traces with them and builds
 * no BVH of its own: the same rays (core/embree/node_rays.cpp serves both),
 * without a second BVH build (garden: 0.07 s).
 *
 * Options (kOptions below, printed by `lmm modules`): threads=N, Embree's
 * BVH build threads (0: all cores); the host supplies its --threads.
 * own_bvh=1: build the module's own BVH even where the host offers its rays
 * (comparisons; the same values).
 * Limits: the segment starts at x (a node is a free point, not a surface
 * point); surfaces within the scene's `tolerance` of x do not count, as the
 * contract says. A node lying on a surface is still a hard case, which is why
 * the host places the lattice off the scene's round coordinates.
 */
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <glm/geometric.hpp>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "backends/lmm_module.h"
#include "core/dark_nodes.h"
#include "core/embree/embree_kernel.h"

namespace {

// Errors: last_error returns `error`, an atomic pointer, because query runs
// on many threads at once (LMM_CAP_THREAD_SAFE_QUERY). It points at "", at
// `call_error` (set_scene's message: set_scene never runs beside a query),
// or at one of `query_errors`, which are never changed nor freed before the
// next set_scene or destroy (the contract's lifetime): no thread writes a
// string another thread may be reading. (A failing thread's own
// thread-local string was rewritten by its next failure while another
// thread still read it: ThreadSanitizer saw it.)
struct Context {
  std::atomic<const char*> error{""};
  std::string call_error;
  std::mutex query_error_lock;           // failures only: the hot path takes no lock
  std::deque<std::string> query_errors;  // push_back keeps earlier strings in place
  int threads = 0;
  bool own_bvh = false;                 // option own_bvh=1
  const lmm_host_rays* host = nullptr;  // the host's rays, when used (no kernel then)
  std::vector<std::vector<glm::vec3>> positions;
  std::vector<std::vector<glm::u32vec3>> triangles;
  std::vector<glm::vec3> lights;
  float tolerance = 0.0f;  // hits closer than this to the query point do not count
  std::unique_ptr<lmm::EmbreeKernel> kernel;
  std::atomic<uint64_t> rays{0}, packets{0};
  std::string stats;
};

thread_local std::string g_create_error;

// set_scene's failures.
int fail(Context* c, std::string msg) {
  c->call_error = std::move(msg);
  c->error = c->call_error.c_str();
  return 1;
}
// query's failures, from any thread.
int fail_query(Context* c, std::string msg) {
  std::lock_guard<std::mutex> lock(c->query_error_lock);
  // The same message as the last one is kept once (a failing batch loop).
  if (c->query_errors.empty() || c->query_errors.back() != msg)
    c->query_errors.push_back(std::move(msg));
  c->error = c->query_errors.back().c_str();
  return 1;
}

int probe(char* reason, size_t size) {
  std::snprintf(reason, size, "Embree %d.%d.%d on the CPU", RTC_VERSION_MAJOR, RTC_VERSION_MINOR,
                RTC_VERSION_PATCH);
  return 1;
}

void* create_context(const char* options) {
  auto c = std::make_unique<Context>();
  std::string opts = options ? options : "";
  size_t pos = 0;
  while (pos < opts.size()) {
    size_t end = opts.find(',', pos);
    if (end == std::string::npos) end = opts.size();
    std::string kv = opts.substr(pos, end - pos);
    pos = end + 1;
    if (kv.empty()) continue;
    if (kv.rfind("threads=", 0) == 0) {
      char* e = nullptr;
      long n = std::strtol(kv.c_str() + 8, &e, 10);
      if (kv.size() == 8 || *e || n < 0 || n > 4096) {  // "threads=" alone is no count
        g_create_error = "embree: option " + kv +
                         ": give a whole number of BVH build threads, 0 (all cores) to 4096";
        return nullptr;
      }
      c->threads = int(n);
    } else if (kv == "own_bvh=0" || kv == "own_bvh=1") {
      c->own_bvh = kv.back() == '1';
    } else {
      g_create_error = "embree: unknown option \"" + kv +
                       "\"; the options are threads=N and own_bvh=0|1 (lmm modules)";
      return nullptr;
    }
  }
  return c.release();
}

void* create(const char* options) {
  try {
    return create_context(options);
  } catch (const std::exception& e) {
    g_create_error = std::string("embree: create failed: ") + e.what();
    return nullptr;
  }
}

void destroy(void* ctx) {
  delete static_cast<Context*>(ctx);
}

int set_scene_desc(Context* c, const lmm_scene_desc* s) {
  c->error = "";
  c->query_errors.clear();                              // no query runs beside set_scene
  if (!s || s->struct_size < LMM_SCENE_DESC_SIZE_V1_0)  // it reads no grid
    return fail(c, "embree: set_scene: scene description missing or from an older host");
  c->kernel.reset();
  c->host = nullptr;
  // The host's rays (ABI 1.5) over the same objects, unless told otherwise:
  // then the triangles are checked but not copied.
  const lmm_host_rays* h = s->struct_size >= LMM_SCENE_DESC_SIZE_V1_5 ? s->host_rays : nullptr;
  const bool use_host = !c->own_bvh && h && h->struct_size >= sizeof(lmm_host_rays) &&
                        h->transmittance && h->opaque_blocker;
  c->positions.assign(use_host ? 0 : s->object_count, {});
  c->triangles.assign(use_host ? 0 : s->object_count, {});
  std::vector<lmm::KernelObject> objs;
  for (uint32_t i = 0; i < s->object_count; ++i) {
    const lmm_object_desc& o = s->objects[i];
    if ((o.vertex_count && !o.positions) || (o.triangle_count && !o.indices))
      return fail(c, "embree: set_scene: object " + std::to_string(i) + " has a null array");
    for (uint32_t k = 0; k < 3 * o.triangle_count; ++k)
      if (o.indices[k] >= o.vertex_count)
        return fail(c, "embree: set_scene: object " + std::to_string(i) + " triangle " +
                           std::to_string(k / 3) + " has a vertex index out of range");
    if (use_host) continue;
    auto* p = reinterpret_cast<const glm::vec3*>(o.positions);
    auto* t = reinterpret_cast<const glm::u32vec3*>(o.indices);
    c->positions[i].assign(p, p + o.vertex_count);
    c->triangles[i].assign(t, t + o.triangle_count);
    objs.push_back(
        {c->positions[i].data(), o.vertex_count, c->triangles[i].data(), o.triangle_count, o.kt});
  }
  c->tolerance = std::max(0.0f, s->tolerance);
  c->lights.clear();
  for (uint32_t l = 0; l < s->light_count; ++l)
    c->lights.push_back(
        {s->light_positions[3 * l], s->light_positions[3 * l + 1], s->light_positions[3 * l + 2]});
  if (use_host) {
    c->host = h;
    return 0;
  }
  try {
    c->kernel = std::make_unique<lmm::EmbreeKernel>(std::move(objs), c->threads);
  } catch (const std::exception& e) {
    return fail(c, std::string("embree: ") + e.what());
  }
  return 0;
}

int query_points(Context* c, uint32_t light, const float* points, uint32_t count, float* out) {
  if (!c->kernel && !c->host) return fail_query(c, "embree: query before set_scene");
  if (count && (!points || !out)) return fail_query(c, "embree: query: points or out is NULL");
  if (light >= c->lights.size())
    return fail_query(c, "embree: light " + std::to_string(light) +
                             " does not exist (the scene has " + std::to_string(c->lights.size()) +
                             ")");
  const glm::vec3 L = c->lights[light];
  uint64_t packets = (count + 15) / 16;
  if (c->kernel) {
    packets = c->kernel->node_transmittance(points, count, L, c->tolerance, out);
  } else if (c->host->transmittance(c->host->host, points, count, &L.x, c->tolerance, out) != 0) {
    return fail_query(c, "embree: the host's rays (transmittance) failed");
  }
  const uint64_t rays = count;
  c->rays += rays, c->packets += packets;
  return 0;
}

// No exception may cross the C ABI: one becomes an error return.
int set_scene(void* ctx, const lmm_scene_desc* s) {
  auto* c = static_cast<Context*>(ctx);
  try {
    return set_scene_desc(c, s);
  } catch (const std::exception& e) {
    c->kernel.reset();
    return fail(c, std::string("embree: set_scene failed: ") + e.what());
  }
}

int query(void* ctx, uint32_t light, const float* points, uint32_t count, float* out) {
  auto* c = static_cast<Context*>(ctx);
  try {
    return query_points(c, light, points, count, out);
  } catch (const std::exception& e) {
    return fail_query(c, std::string("embree: query failed: ") + e.what());
  } catch (...) {
    return fail_query(c, "embree: query failed with an unknown exception");
  }
}

// query's values, then the blocker's distance where a node is in shadow
// (v == 0: an opaque surface lies between; kt > 0 surfaces never give 0).
int query_blockers(void* ctx, uint32_t light, const float* points, uint32_t count, float* out,
                   float* dist) {
  auto* c = static_cast<Context*>(ctx);
  try {
    if (count && !dist) return fail_query(c, "embree: query_blockers: dist is NULL");
    if (const int rc = query_points(c, light, points, count, out)) return rc;
    // The shadowed points' blockers, together (packets of neighbours).
    const glm::vec3 L = c->lights[light];
    const bool ok = lmm::dark_node_blockers(
        points, count, out, dist, [&](const float* xs, uint32_t m, float* ds) {
          if (c->kernel) {
            c->kernel->node_blockers(xs, m, L, c->tolerance, ds);
            return true;
          }
          return c->host->opaque_blocker(c->host->host, xs, m, &L.x, c->tolerance, ds) == 0;
        });
    if (!ok) return fail_query(c, "embree: the host's rays (opaque_blocker) failed");
    return 0;
  } catch (const std::exception& e) {
    return fail_query(c, std::string("embree: query_blockers failed: ") + e.what());
  } catch (...) {
    return fail_query(c, "embree: query_blockers failed with an unknown exception");
  }
}

const char* last_error(void* ctx) {
  return ctx ? static_cast<Context*>(ctx)->error.load() : g_create_error.c_str();
}

const char* stats_json(void* ctx) {
  auto* c = static_cast<Context*>(ctx);
  c->stats = "{\"occlusion_rays\": " + std::to_string(c->rays.load()) +
             ", \"packets16\": " + std::to_string(c->packets.load()) + ", \"bvh\": \"" +
             (c->host ? "host" : "own") + "\"}";
  return c->stats.c_str();
}

const lmm_option_desc kOptions[] = {
    {"threads", "int 0..4096", "0", "threads building the BVH (0: all cores)",
     LMM_HOST_SETTING_THREADS},
    {"own_bvh", "0|1", "0",
     "1: build the module's own BVH even where the host offers its rays (the same values)",
     LMM_HOST_SETTING_NONE},
};

const lmm_module_v1 kModule = {
    .abi_version = LMM_MODULE_ABI_VERSION,
    .struct_size = sizeof(lmm_module_v1),
    .name = "embree",
    .version = "1.0.0",
    .description = "Embree rays from each node to the light; transmittance through kt surfaces",
    .capabilities =
        LMM_CAP_TRANSPARENT_OCCLUDERS | LMM_CAP_THREAD_SAFE_QUERY | LMM_CAP_BLOCKER_DISTANCE,
    .probe = probe,
    .create = create,
    .destroy = destroy,
    .set_scene = set_scene,
    .query = query,
    .last_error = last_error,
    .stats_json = stats_json,
    .camera_depth = nullptr,  // the host's own Embree stage is the same rays
    .query_blockers = query_blockers,
    .options = kOptions,
    .option_count = sizeof kOptions / sizeof kOptions[0],
    .alias = nullptr,
    .query_nodes = nullptr,
};

}  // namespace

LMM_MODULE_DEFINE_ENTRY(kModule)

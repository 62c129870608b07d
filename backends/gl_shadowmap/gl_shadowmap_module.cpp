/* Module `gl-shadowmap`: node visibility from cube-face shadow maps (the
 * paper's LMM-SM, shared/paper.md §3) and the camera.depth stage as a GL
 * visibility buffer, both headless (EGL, OpenGL 4.5 core).
 *
 * Computes: for light L and nodes x, V = 1 if no opaque surface lies between
 * x and L according to L's shadow map, else 0 (shadow_maps.h: faces, the
 * stored distance, the bias, the lookup); with query_blockers (ABI 1.3,
 * LMM_CAP_BLOCKER_DISTANCE, for `--penumbra light`) also the distance from x
 * to its blocker, d - map: the surface the map holds, the nearest the light. Objects with kt > 0
 * are left out of the maps: the module does not declare LMM_CAP_TRANSPARENT_OCCLUDERS, so the host
 * multiplies in their transmittance for the nodes called lit (and only in scenes that have such
 * objects). camera_depth: visibility_buffer.h.
 *
 * Options ("key=value,..."): size=N texels per face edge (default 1024);
 * slope=F slope-bias factor (1.5); lookup=cpu|gpu where steps 7.4-7.5 run
 * (cpu: read the rendered rectangles back, default; gpu: a compute shader);
 * cull=0|1 draw only the triangles that can reach each pass's rectangle
 * (CPU culling against its pyramid, default 1); cache_mb=M CPU copies of
 * faces kept (1024); edge_rays=0|1 (default 1, lookup=cpu only): re-test
 * the nodes the map is unsure of with exact Embree rays (below).
 *
 * Precision and what error remains: each map is rendered from the light
 * with vertices uploaded as float(p - L) computed in double and stores the
 * linear distance |p - L| in R32F, so relative rounding is ~1e-7 of the
 * distance to the light whatever the scene's offset from the origin (1e5
 * away changes nothing). Depth is reversed float Z with an infinite far
 * plane and only orders fragments. The remaining error is the map's
 * sampling: a node is compared with the surface seen through its texel's
 * centre, up to half a texel (a footprint of 2 d / N at distance d) beside
 * the node's own ray. The slope bias (slope * half a texel's change of the
 * distance across the surface, at most 8 footprints) plus tolerance + 2e-6 d
 * keeps nodes just in front of a surface lit; as a result the answer can
 * differ from an exact ray (the embree module) only for nodes within about
 * one texel footprint of a shadow boundary: beside an occluder's silhouette
 * as seen from L, or within the bias in front of / behind a surface.
 * Occluders nearer to L than 1e-7 of the scene's radius are clipped away.
 *
 * Edge rays (edge_rays=1, the default, with lookup=cpu): a node whose
 * comparison differs from that against any texel of its 3x3 neighbourhood
 * (a shadow edge or depth step in the map within a texel footprint), or
 * whose neighbourhood leaves the face, is re-tested with an Embree occlusion
 * ray to L over the opaque triangles (BVH built with the maps, in
 * lightmesh.setup), with the embree module's rules: no hit within
 * `tolerance` of the node or at the light. What remains is an occluder that
 * no texel centre of the 3x3 neighbourhood sees (smaller than a texel,
 * wholly between centres): the map gives no sign of it. stats_json counts
 * the re-tested nodes (shadow.edge_rays) and their time (edge_ms). The GPU
 * lookup (lookup=gpu) has no such fallback: its answers are the map's.
 *
 * Limits: one GL context per module context, not thread-safe (the host
 * serialises queries and sends all of a light's nodes in one call); map
 * memory 6 N^2 floats on the GPU plus the read-back rectangles.
 */
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "backends/gl_shadowmap/egl_context.h"
#include "backends/gl_shadowmap/gl_scene.h"
#include "backends/gl_shadowmap/shadow_maps.h"
#include "backends/gl_shadowmap/visibility_buffer.h"
#include "backends/lmm_module.h"
#include "core/dark_nodes.h"
#include "core/embree/embree_kernel.h"

namespace {

using namespace lmm::gl;

struct Context {
  std::string error, stats, renderer;
  ShadowOptions opt;
  std::unique_ptr<EglContext> egl;
  SceneGeometry geometry;
  // edge_rays: Embree over the opaque triangles (the arrays it points into).
  std::vector<glm::vec3> exact_positions;
  std::vector<glm::u32vec3> exact_triangles;
  std::unique_ptr<lmm::EmbreeKernel> exact;
  std::unique_ptr<GlGeometry> geo;
  std::unique_ptr<ShadowMaps> maps;
  std::unique_ptr<VisibilityBuffer> camera;
  // query_blockers: the map's distances (blockers=map) or rays (rays, the
  // default): the host's (ABI 1.5), else the edge rays' kernel.
  bool blockers_map = false;
  const lmm_host_rays* host_rays = nullptr;
  float tolerance = 0.0f;
};

thread_local std::string g_create_error;

int fail(Context* c, std::string msg) {
  c->error = "gl-shadowmap: " + std::move(msg);
  return 1;
}

int probe(char* reason, size_t size) {
  std::string msg;
  const bool ok = gl_probe(&msg);
  std::snprintf(reason, size, "%s", msg.c_str());
  return ok ? 1 : 0;
}

bool parse_number(const std::string& s, double lo, double hi, double* out) {
  char* e = nullptr;
  const double v = std::strtod(s.c_str(), &e);
  if (s.empty() || *e || !(v >= lo && v <= hi)) return false;
  *out = v;
  return true;
}

void* create(const char* options) {
  auto c = std::make_unique<Context>();
  const std::string opts = options ? options : "";
  size_t pos = 0;
  while (pos < opts.size()) {
    size_t end = opts.find(',', pos);
    if (end == std::string::npos) end = opts.size();
    const std::string kv = opts.substr(pos, end - pos);
    pos = end + 1;
    if (kv.empty()) continue;
    const size_t eq = kv.find('=');
    const std::string key = kv.substr(0, eq),
                      val = eq == std::string::npos ? "" : kv.substr(eq + 1);
    double v = 0;
    if (key == "size" && parse_number(val, 1, 32768, &v) && v == double(int(v))) {
      c->opt.size = int(v);
    } else if (key == "slope" && parse_number(val, 0, 1e6, &v)) {
      c->opt.slope = v;
    } else if (key == "cache_mb" && parse_number(val, 0, 1e9, &v)) {
      c->opt.cache_mb = v;
    } else if (key == "cull" && (val == "0" || val == "1")) {
      c->opt.cull = val == "1";
    } else if (key == "lookup" && (val == "cpu" || val == "gpu")) {
      c->opt.gpu_lookup = val == "gpu";
    } else if (key == "edge_rays" && (val == "0" || val == "1")) {
      c->opt.edge_rays = val == "1";
    } else if (key == "blockers" && (val == "rays" || val == "map")) {
      c->blockers_map = val == "map";
    } else {
      g_create_error = "gl-shadowmap: bad option \"" + kv +
                       "\"; options are size=N (texels per cube face edge), slope=F, "
                       "lookup=cpu|gpu, cull=0|1, cache_mb=M, edge_rays=0|1, blockers=rays|map "
                       "(lmm modules)";
      return nullptr;
    }
  }
  std::string msg;
  if (!gl_probe(&msg)) {
    g_create_error = "gl-shadowmap: " + msg;
    return nullptr;
  }
  c->renderer = msg;
  try {
    c->egl = std::make_unique<EglContext>();
  } catch (const std::exception& e) {
    g_create_error = std::string("gl-shadowmap: ") + e.what();
    return nullptr;
  }
  return c.release();
}

void destroy(void* ctx) {
  auto* c = static_cast<Context*>(ctx);
  if (c->egl) {
    try {
      EglContext::Current cur(*c->egl);
      c->maps.reset();
      c->camera.reset();
      c->geo.reset();
    } catch (...) {
      // The context is going anyway; its objects go with it.
    }
  }
  delete c;
}

// The Embree kernel of the edge rays (lookup=cpu, edge_rays=1), made with
// the maps: one object, the opaque triangles of the merged geometry (the
// maps' triangles; float positions as the host gave them); none when nothing
// is opaque.
void make_maps(Context* c) {
  c->exact.reset();
  if (c->opt.edge_rays && !c->opt.gpu_lookup && c->geometry.opaque_triangles > 0) {
    const SceneGeometry& g = c->geometry;
    c->exact_positions.assign(g.positions.begin(), g.positions.end());
    c->exact_triangles.resize(g.opaque_triangles);
    std::memcpy(c->exact_triangles.data(), g.indices.data(),
                size_t(g.opaque_triangles) * sizeof(glm::u32vec3));
    c->exact = std::make_unique<lmm::EmbreeKernel>(
        std::vector<lmm::KernelObject>{{c->exact_positions.data(), c->exact_positions.size(),
                                        c->exact_triangles.data(), c->exact_triangles.size(),
                                        0.0f}},
        0);
  }
  c->maps = std::make_unique<ShadowMaps>(c->geometry, *c->geo, c->opt, c->exact.get());
}

int set_scene(void* ctx, const lmm_scene_desc* s) {
  auto* c = static_cast<Context*>(ctx);
  if (!s || s->struct_size < LMM_SCENE_DESC_SIZE_V1_0)
    return fail(c, "set_scene: scene description missing or from an older host");
  try {
    EglContext::Current cur(*c->egl);
    c->maps.reset();
    c->camera.reset();
    c->geo.reset();
    const std::string err = SceneGeometry::build(*s, &c->geometry);
    if (!err.empty()) return fail(c, "set_scene: " + err);
    c->tolerance = s->tolerance;
    const lmm_host_rays* h = s->struct_size >= LMM_SCENE_DESC_SIZE_V1_5 ? s->host_rays : nullptr;
    c->host_rays = h && h->struct_size >= sizeof(lmm_host_rays) ? h : nullptr;
    c->geo = std::make_unique<GlGeometry>(c->geometry);
    // With a light-mesh grid the host will ask for nodes: make the maps (and
    // compile their shaders) and the edge rays' BVH now, in lightmesh.setup.
    // A context used only for camera depth never makes them.
    if (s->struct_size >= LMM_SCENE_DESC_SIZE_V1_1 && s->grid_step > 0) make_maps(c);
  } catch (const std::exception& e) {
    return fail(c, std::string("set_scene: ") + e.what());
  }
  return 0;
}

// query, and with dist the blockers' distances (ABI 1.3, query_blockers).
int lookup(void* ctx, uint32_t light, const float* points, uint32_t count, float* out,
           float* dist) {
  auto* c = static_cast<Context*>(ctx);
  if (!c->geo) return fail(c, "query before set_scene");
  if (light >= c->geometry.lights.size())
    return fail(c, "light " + std::to_string(light) + " does not exist (the scene has " +
                       std::to_string(c->geometry.lights.size()) + ")");
  try {
    EglContext::Current cur(*c->egl);
    if (!c->maps) make_maps(c);
    c->maps->query(light, points, count, out, dist);
  } catch (const std::exception& e) {
    return fail(c, std::string("query: ") + e.what());
  }
  return 0;
}

int query(void* ctx, uint32_t light, const float* points, uint32_t count, float* out) {
  return lookup(ctx, light, points, count, out, nullptr);
}

int query_blockers(void* ctx, uint32_t light, const float* points, uint32_t count, float* out,
                   float* dist) {
  auto* c = static_cast<Context*>(ctx);
  if (count && !dist) return fail(c, "query_blockers: dist is NULL");
  if (c->blockers_map) return lookup(ctx, light, points, count, out, dist);
  if (const int rc = lookup(ctx, light, points, count, out, nullptr)) return rc;
  // The map's blocker is the surface nearest the light; the method sizes
  // penumbrae by the one nearest the node (the host's rays), measured the
  // better (backends/gl_shadowmap/README.md): closest hits for the nodes
  // in shadow, in the order given.
  if (!c->host_rays && !c->exact)
    return fail(c,
                "query_blockers: blockers=rays needs the host's rays (a host of ABI 1.5) or "
                "edge_rays=1 with lookup=cpu; or give --module-options blockers=map");
  const glm::vec3 L(c->geometry.lights[light]);  // the host's floats, exactly
  const bool ok = lmm::dark_node_blockers(
      points, count, out, dist, [&](const float* xs, uint32_t m, float* ds) {
        if (c->host_rays)
          return c->host_rays->opaque_blocker(c->host_rays->host, xs, m, &L.x, c->tolerance, ds) ==
                 0;
        c->exact->node_blockers(xs, m, L, c->tolerance, ds);
        return true;
      });
  return ok ? 0 : fail(c, "query_blockers: the host's rays (opaque_blocker) failed");
}

int camera_depth(void* ctx, const lmm_camera_desc* cam, uint32_t w, uint32_t h,
                 uint32_t* object_ids, uint32_t* triangle_ids) {
  auto* c = static_cast<Context*>(ctx);
  if (!c->geo) return fail(c, "camera_depth before set_scene");
  if (!cam || cam->struct_size < sizeof(lmm_camera_desc))
    return fail(c, "camera_depth: camera description missing or from an older host");
  try {
    EglContext::Current cur(*c->egl);
    if (!c->camera) c->camera = std::make_unique<VisibilityBuffer>(c->geometry, *c->geo);
    c->camera->render(*cam, w, h, object_ids, triangle_ids);
  } catch (const std::exception& e) {
    return fail(c, std::string("camera_depth: ") + e.what());
  }
  return 0;
}

const char* last_error(void* ctx) {
  return ctx ? static_cast<Context*>(ctx)->error.c_str() : g_create_error.c_str();
}

const char* stats_json(void* ctx) {
  auto* c = static_cast<Context*>(ctx);
  nlohmann::json j{{"renderer", c->renderer},
                   {"map_size", c->opt.size},
                   {"lookup", c->opt.gpu_lookup ? "gpu" : "cpu"},
                   {"edge_rays_enabled", c->exact != nullptr}};
  if (c->maps) {
    const ShadowStats& s = c->maps->stats();
    nlohmann::json passes = nlohmann::json::array();
    for (const PassRecord& p : s.passes)
      passes.push_back({{"light", p.light},
                        {"face", p.face},
                        {"rect", {p.x0, p.y0, p.w, p.h}},
                        {"gpu_ms", p.gpu_ms}});
    j["shadow"] = {{"faces_rendered", s.faces_rendered},
                   {"texels_rendered", s.texels_rendered},
                   {"triangles_drawn", s.triangles_drawn},
                   {"cull_ms", s.cull_ms},
                   {"gpu_ms", s.gpu_ms},
                   {"readback_ms", s.readback_ms},
                   {"upload_ms", s.upload_ms},
                   {"lookup_ms", s.lookup_ms},
                   {"lookup_gpu_ms", s.lookup_gpu_ms},
                   {"query_ms", s.query_ms},
                   {"edge_rays", s.edge_rays},
                   {"edge_ms", s.edge_ms},
                   {"edge_blockers", s.edge_blockers},
                   {"nodes_looked_up", s.nodes},
                   {"queries", s.queries},
                   {"passes", passes}};
  }
  if (c->camera) {
    const CameraStats& s = c->camera->stats();
    j["camera"] = {{"frames", s.frames},
                   {"pixels", s.pixels},
                   {"gpu_ms", s.gpu_ms},
                   {"readback_ms", s.readback_ms},
                   {"upload_ms", s.upload_ms}};
  }
  c->stats = j.dump();
  return c->stats.c_str();
}

// The keys create() parses (the header block says more of each).
const lmm_option_desc kOptions[] = {
    {"size", "int 1..32768", "1024", "texels per cube-face edge", LMM_HOST_SETTING_NONE},
    {"slope", "float >= 0", "1.5", "slope-bias factor (half-texel distance changes)",
     LMM_HOST_SETTING_NONE},
    {"lookup", "cpu|gpu", "cpu", "where nodes are compared with the maps", LMM_HOST_SETTING_NONE},
    {"cull", "0|1", "1", "draw only triangles that can reach each pass's rectangle",
     LMM_HOST_SETTING_NONE},
    {"cache_mb", "float >= 0", "1024", "CPU copies of rendered faces kept, in MB",
     LMM_HOST_SETTING_NONE},
    {"edge_rays", "0|1", "1", "re-test nodes the map is unsure of with Embree rays (lookup=cpu)",
     LMM_HOST_SETTING_NONE},
    {"blockers", "rays|map", "rays",
     "--penumbra light's blocker distances: closest hits (the host's rays) or the map's",
     LMM_HOST_SETTING_NONE},
};

const lmm_module_v1 kModule = {
    .abi_version = LMM_MODULE_ABI_VERSION,
    .struct_size = sizeof(lmm_module_v1),
    .name = "gl-shadowmap",
    .version = "1.1.0",
    .description =
        "LMM-SM: cube-face shadow maps of each light (OpenGL 4.5, headless EGL); GL camera depth",
    .capabilities = LMM_CAP_CAMERA_DEPTH | LMM_CAP_BLOCKER_DISTANCE,
    .probe = probe,
    .create = create,
    .destroy = destroy,
    .set_scene = set_scene,
    .query = query,
    .last_error = last_error,
    .stats_json = stats_json,
    .camera_depth = camera_depth,
    .query_blockers = query_blockers,
    .options = kOptions,
    .option_count = sizeof kOptions / sizeof kOptions[0],
    .alias = "gl",
    .query_nodes = nullptr,  // the maps are looked up by position
};

}  // namespace

LMM_MODULE_DEFINE_ENTRY(kModule)

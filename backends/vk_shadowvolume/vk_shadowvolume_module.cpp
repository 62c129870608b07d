/* Module `vk-shadowvolume`: node -> light visibility by stencil shadow
 * volumes on a headless Vulkan device (paper §4, LMM-SV): per node layer an
 * orthographic view whose pixel centres are the nodes, depth cleared to the
 * layer plane, z-fail two-sided counting of the capped volume (silhouette/),
 * the stencil cleared to c(v) for the far caps at infinity (sv_geometry.h),
 * the stencil read back: 0 = lit. See README.md for options and limits.
 *
 * The stencil is 8 bits and wraps (INCREMENT/DECREMENT_AND_WRAP): it holds
 * the crossing count mod 256, so a node behind exactly 256, 512, ...
 * crossings reads 0 and is called lit; any other count != 0 is shadow. */
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "backends/lmm_module.h"
#include "backends/vk_shadowvolume/layer_plan.h"
#include "backends/vk_shadowvolume/sv_geometry.h"
#include "backends/vk_shadowvolume/sv_renderer.h"
#include "backends/vk_shadowvolume/vk_device.h"
#ifdef LMM_VK_HAVE_SILHOUETTE
#include "silhouette/silhouette.h"
#endif

namespace {

using namespace lmm;

struct Options {
  vk::DeviceOptions device;
  std::string volume = "auto";  // auto | silhouette | triangles
  int axis = -1;                // -1 auto, else 0..2
  int sign = 0;                 // 0 auto, +-1
  int max_page = 0;             // > 0: pages (and tiles) at most this many pixels wide (tests)
};

struct LightState {
  bool built = false;
  std::vector<float> vertices;    // x y z w per vertex, grid units
  std::vector<uint32_t> indices;  // triangle list, far cap left out
  int uploaded_axis = -1, uploaded_sign = 0;
  std::vector<double> keys;  // per uploaded triangle, descending: its farthest s * g_axis
  uint64_t volume_triangles = 0, silhouette_edges = 0, coplanar_skipped = 0;
  std::map<int, sv::ViewDir> views;  // per layer axis
  // The stencil of every tile rendered so far, by (axis, layer): later
  // (lazy) queries for nodes inside them are answered without a pass.
  struct Kept {
    int x0, y0, w, h;
    std::vector<uint8_t> stencil;
  };
  std::map<std::pair<int, int>, std::vector<Kept>> kept;
  const uint8_t* lookup(int axis, const sv::Node& n) const {
    auto it = kept.find({axis, n.n[axis]});
    if (it == kept.end()) return nullptr;
    const int b = n.n[sv::axis_b(axis)], c = n.n[sv::axis_c(axis)];
    for (const Kept& k : it->second)
      if (b >= k.x0 && b < k.x0 + k.w && c >= k.y0 && c < k.y0 + k.h)
        return &k.stencil[size_t(c - k.y0) * k.w + (b - k.x0)];
    return nullptr;
  }
};

struct Context {
  std::string error, stats;
  Options opt;
  std::unique_ptr<sv::Renderer> gpu;
  // Scene: opaque triangles in world space (for the silhouette library) and
  // in grid units (for the volume fallback and c(v)).
  std::vector<std::vector<float>> positions;
  std::vector<std::vector<uint32_t>> indices;
  sv::Triangles tris;
  std::vector<sv::Vec3> lights;  // grid units
  double origin[3] = {0, 0, 0}, h = 0;
  double tolerance = 0;  // scene units: hits this close to a node do not block
  uint32_t dims[3] = {0, 0, 0};
  uint64_t transparent_ignored = 0;
#ifdef LMM_VK_HAVE_SILHOUETTE
  std::unique_ptr<silhouette::Topology> topo;
#endif
  std::vector<LightState> light_state;
  // statistics
  uint64_t nodes = 0, layers = 0, queries = 0, tiles_pixels = 0, kept_hits = 0;
  double volume_ms = 0, silhouette_ms = 0, plan_ms = 0, readback_ms = 0;
  std::string volume_kind;
};

thread_local std::string g_create_error;

int fail(Context* c, std::string msg) {
  c->error = "vk-shadowvolume: " + std::move(msg);
  return 1;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '"' || ch == '\\')
      o += '\\', o += ch;
    else if (static_cast<unsigned char>(ch) < 0x20)
      o += ' ';
    else
      o += ch;
  }
  return o;
}

int probe(char* reason, size_t size) {
  std::string text;
  const bool ok = vk::probe(&text);
  std::snprintf(reason, size, "%s", text.c_str());
  return ok ? 1 : 0;
}

bool parse_options(const std::string& opts, Options* o, std::string* why) {
  if (const char* env = std::getenv("LMM_VK_VALIDATION")) o->device.validation = env[0] == '1';
  size_t pos = 0;
  while (pos < opts.size()) {
    size_t end = opts.find(',', pos);
    if (end == std::string::npos) end = opts.size();
    const std::string kv = opts.substr(pos, end - pos);
    pos = end + 1;
    if (kv.empty()) continue;
    const size_t eq = kv.find('=');
    const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (k == "validation" && (v == "0" || v == "1")) {
      o->device.validation = v == "1";
    } else if (k == "device") {
      o->device.device_filter = v;
    } else if (k == "format" && (v == "auto" || v == "d32s8" || v == "d24s8")) {
      o->device.format = v;
    } else if (k == "volume" && (v == "auto" || v == "silhouette" || v == "triangles")) {
      o->volume = v;
    } else if (k == "axis" && (v == "auto" || v == "x" || v == "y" || v == "z")) {
      o->axis = v == "auto" ? -1 : v[0] - 'x';
    } else if (k == "sign" && (v == "auto" || v == "+" || v == "-")) {
      o->sign = v == "auto" ? 0 : (v == "+" ? 1 : -1);
    } else if (k == "max_page" && !v.empty() && v.size() < 6 &&
               v.find_first_not_of("0123456789") == std::string::npos && std::stoi(v) >= 1) {
      o->max_page = std::stoi(v);
    } else {
      *why = "vk-shadowvolume: bad option \"" + kv +
             "\"; options: validation=0|1, device=NAME-SUBSTRING, format=auto|d32s8|d24s8, "
             "volume=auto|silhouette|triangles, axis=auto|x|y|z, sign=auto|+|-, max_page=PIXELS "
             "(lmm modules)";
      return false;
    }
  }
#ifndef LMM_VK_HAVE_SILHOUETTE
  if (o->volume == "silhouette") {
    *why = "vk-shadowvolume: volume=silhouette, but this build has no silhouette library";
    return false;
  }
#endif
  return true;
}

void* create(const char* options) {
  auto c = std::make_unique<Context>();
  if (!parse_options(options ? options : "", &c->opt, &g_create_error)) return nullptr;
  std::string why;
  auto dev = vk::Device::create(c->opt.device, &why);
  if (!dev) {
    g_create_error = "vk-shadowvolume: " + why;
    return nullptr;
  }
  c->gpu = sv::Renderer::create(std::move(dev), &why);
  if (!c->gpu) {
    g_create_error = why;
    return nullptr;
  }
  return c.release();
}

void destroy(void* ctx) {
  delete static_cast<Context*>(ctx);
}

int set_scene(void* ctx, const lmm_scene_desc* s) {
  auto* c = static_cast<Context*>(ctx);
  if (!s || s->struct_size < LMM_SCENE_DESC_SIZE_V1_1)
    return fail(c, "set_scene: the host is older than module ABI 1.1 (no light-mesh grid)");
  if (!(s->grid_step > 0.0))
    return fail(c,
                "set_scene: no light-mesh grid (grid_step = 0); this module renders node "
                "layers and answers only for grid nodes; use --visibility embree");
  c->gpu->clear_slots();
  c->h = s->grid_step;
  c->tolerance = std::isfinite(s->tolerance) && s->tolerance > 0 ? double(s->tolerance) : 0.0;
  for (int a = 0; a < 3; ++a) c->origin[a] = s->grid_origin[a], c->dims[a] = s->grid_dims[a];
  c->positions.clear(), c->indices.clear();
  c->tris = {};
  c->transparent_ignored = 0;
  for (uint32_t i = 0; i < s->object_count; ++i) {
    const lmm_object_desc& o = s->objects[i];
    if ((o.vertex_count && !o.positions) || (o.triangle_count && !o.indices))
      return fail(c, "set_scene: object " + std::to_string(i) + " has a null array");
    for (uint64_t k = 0; k < uint64_t(o.triangle_count) * 3; ++k)
      if (o.indices[k] >= o.vertex_count)
        return fail(c, "set_scene: object " + std::to_string(i) + " triangle " +
                           std::to_string(k / 3) + " has a vertex index out of range");
    // No LMM_CAP_TRANSPARENT_OCCLUDERS: glass is left to the host's kt pass.
    if (o.kt > 0.0f) {
      c->transparent_ignored += o.triangle_count;
      continue;
    }
    c->positions.emplace_back(o.positions, o.positions + size_t(o.vertex_count) * 3);
    c->indices.emplace_back(o.indices, o.indices + size_t(o.triangle_count) * 3);
    auto grid = [&](uint32_t v) {
      sv::Vec3 p;
      for (int a = 0; a < 3; ++a) p[a] = (double(o.positions[3 * v + a]) - c->origin[a]) / c->h;
      return p;
    };
    for (uint32_t t = 0; t < o.triangle_count; ++t) {
      const uint32_t* f = &o.indices[3 * t];
      if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) {
        ++c->tris.degenerate;
        continue;
      }
      c->tris.a.push_back(grid(f[0])), c->tris.b.push_back(grid(f[1]));
      c->tris.c.push_back(grid(f[2]));
    }
  }
  c->lights.clear();
  for (uint32_t l = 0; l < s->light_count; ++l) {
    sv::Vec3 p;
    for (int a = 0; a < 3; ++a)
      p[a] = (double(s->light_positions[3 * l + a]) - c->origin[a]) / c->h;
    c->lights.push_back(p);
  }
  c->light_state.assign(s->light_count, {});
#ifdef LMM_VK_HAVE_SILHOUETTE
  c->topo.reset();
  if (c->opt.volume != "triangles") {
    std::vector<silhouette::MeshView> views;
    for (size_t i = 0; i < c->positions.size(); ++i)
      views.push_back({c->positions[i], c->indices[i]});
    try {
      c->topo = silhouette::Topology::build(views);
    } catch (const std::exception& e) {
      return fail(c, std::string("set_scene: silhouette topology: ") + e.what());
    }
  }
#endif
  return 0;
}

// The light's closed volume as a triangle list in grid units, far cap left
// out (sv_geometry.h: the stencil clear value c(v) stands for it).
bool build_volume(Context* c, uint32_t light, std::string* why) {
  const auto t0 = std::chrono::steady_clock::now();
  LightState& ls = c->light_state[light];
  std::vector<float> v4;  // x, y, z, w per vertex in grid units
  std::vector<uint32_t> idx;
#ifdef LMM_VK_HAVE_SILHOUETTE
  if (c->topo) {
    float L[3];
    for (int a = 0; a < 3; ++a) L[a] = float(c->lights[light][a] * c->h + c->origin[a]);
    const auto ts = std::chrono::steady_clock::now();
    silhouette::Volume vol = silhouette::shadow_volume(*c->topo, L);
    c->silhouette_ms += ms_since(ts);
    v4.resize(vol.vertices.size());
    for (size_t i = 0; i < vol.vertices.size(); i += 4) {
      const double w = vol.vertices[i + 3];
      for (int a = 0; a < 3; ++a)
        v4[i + a] = float(w != 0.0 ? (double(vol.vertices[i + a]) / w - c->origin[a]) / c->h
                                   : double(vol.vertices[i + a]));
      v4[i + 3] = w != 0.0 ? 1.0f : 0.0f;
    }
    idx = std::move(vol.indices);
    ls.silhouette_edges = vol.stats.silhouette_edges;
    ls.coplanar_skipped = vol.stats.coplanar_skipped;
    c->volume_kind = "silhouette";
  }
#endif
  if (idx.empty() && v4.empty()) {
    sv::VolumeMesh m = sv::per_triangle_volume(c->tris, c->lights[light]);
    v4 = std::move(m.vertices);
    idx = std::move(m.indices);
    ls.coplanar_skipped = m.coplanar_skipped;
    if (c->volume_kind.empty()) c->volume_kind = "per-triangle";
  }
  // The contract's tolerance (no hit within `tolerance` of the query point
  // blocks): every finite vertex moves away from the light along its light
  // ray by the tolerance. Side faces stay in their planes (those hold the
  // light); caps move by the tolerance, so a node lying on an occluder's
  // face is outside that face's volume, as with rays (hard.nodes_on_surface).
  if (c->tolerance > 0) {
    const double t = c->tolerance / c->h;
    const sv::Vec3& Lg = c->lights[light];
    for (size_t i = 0; i + 3 < v4.size(); i += 4) {
      if (v4[i + 3] == 0.0f) continue;
      double d[3], len = 0;
      for (int a = 0; a < 3; ++a) d[a] = double(v4[i + a]) - Lg[a], len += d[a] * d[a];
      len = std::sqrt(len);
      if (!(len > 0)) continue;
      for (int a = 0; a < 3; ++a) v4[i + a] = float(double(v4[i + a]) + d[a] / len * t);
    }
  }
  // The far cap has no finite image under an orthographic view: left out.
  size_t kept = 0;
  for (size_t t = 0; t + 2 < idx.size(); t += 3) {
    bool finite = false;
    for (int k = 0; k < 3; ++k) {
      if (size_t(idx[t + k]) * 4 + 3 >= v4.size()) {
        *why = "internal: shadow-volume index out of range";
        return false;
      }
      finite |= v4[size_t(idx[t + k]) * 4 + 3] != 0.0f;
    }
    if (!finite) continue;
    std::copy_n(&idx[t], 3, &idx[kept]);
    kept += 3;
  }
  idx.resize(kept);
  const uint64_t tris = kept / 3;
  ls.volume_triangles = tris;
  ls.vertices = std::move(v4);
  ls.indices = std::move(idx);
  ls.built = true;
  c->volume_ms += ms_since(t0);
  return true;
}

// Uploads the light's volume sorted by how far behind a layer plane (along
// the view) each triangle reaches: a triangle wholly in front of a layer's
// plane only has fragments that pass the depth test (no stencil change), so
// layer k draws just the prefix of triangles reaching s * g_axis >= s * k.
bool upload_sorted(Context* c, uint32_t light, int axis, int sign, std::string* why) {
  LightState& ls = c->light_state[light];
  if (ls.uploaded_axis == axis && ls.uploaded_sign == sign) return true;
  const auto t0 = std::chrono::steady_clock::now();
  const size_t n = ls.indices.size() / 3;
  std::vector<std::pair<double, uint32_t>> key(n);
  for (size_t t = 0; t < n; ++t) {
    double k = -HUGE_VAL;
    for (int v = 0; v < 3; ++v) {
      const float* p = &ls.vertices[size_t(ls.indices[3 * t + v]) * 4];
      if (p[3] != 0.0f)
        k = std::max(k, sign * double(p[axis]));
      else if (sign * p[axis] > 0.0f)
        k = HUGE_VAL;  // reaches infinity behind every layer
    }
    key[t] = {k, uint32_t(t)};
  }
  std::sort(key.begin(), key.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<uint32_t> order(n);
  ls.keys.resize(n);
  for (size_t t = 0; t < n; ++t) order[t] = key[t].second, ls.keys[t] = key[t].first;
  if (!c->gpu->upload(light, ls.vertices, ls.indices, order, why)) return false;
  ls.uploaded_axis = axis, ls.uploaded_sign = sign;
  c->volume_ms += ms_since(t0);
  return true;
}

// `ijk`: the host's node indices (query_nodes, ABI 1.4), or null: then they
// are recovered from the float coordinates, which must lie within 1e-2 h of
// a node (float's 24 bits: not far from the origin on a fine grid).
int query_impl(Context* c, uint32_t light, const float* points, const int32_t* ijk, uint32_t count,
               float* out) {
  if (c->h <= 0.0) return fail(c, "query before set_scene");
  if (light >= c->lights.size())
    return fail(c, "light " + std::to_string(light) + " does not exist (the scene has " +
                       std::to_string(c->lights.size()) + ")");
  ++c->queries;
  if (count == 0) return 0;
  const auto t_plan = std::chrono::steady_clock::now();
  const double volume_before = c->volume_ms;
  const sv::Vec3& L = c->lights[light];
  std::vector<sv::Node> nodes;
  std::vector<uint32_t> slot;  // query index of each node
  nodes.reserve(count), slot.reserve(count);
  for (uint32_t i = 0; i < count; ++i) {
    sv::Node n;
    double g[3];
    for (int a = 0; a < 3; ++a) {
      if (ijk) {
        n.n[a] = ijk[3 * i + a];
        g[a] = double(n.n[a]);
        if (n.n[a] < 0 || uint32_t(n.n[a]) >= c->dims[a])
          return fail(c, "query_nodes: node " + std::to_string(i) + " index " +
                             std::to_string(n.n[a]) + " is outside the grid");
        continue;
      }
      g[a] = (double(points[3 * i + a]) - c->origin[a]) / c->h;
      n.n[a] = int32_t(std::lround(g[a]));
      if (!(std::abs(g[a] - n.n[a]) < 1e-2))
        return fail(c, "query point " + std::to_string(i) + " (" + std::to_string(points[3 * i]) +
                           ", " + std::to_string(points[3 * i + 1]) + ", " +
                           std::to_string(points[3 * i + 2]) +
                           ") is not a light-mesh node; this module answers for grid nodes only");
    }
    if (std::abs(g[0] - L[0]) + std::abs(g[1] - L[1]) + std::abs(g[2] - L[2]) < 1e-9) {
      out[i] = 1.0f;  // the light itself (as the embree module)
      continue;
    }
    nodes.push_back(n), slot.push_back(i);
  }
  c->nodes += nodes.size();
  LightState& ls = c->light_state[light];
  // Stay on the axis the volume is uploaded for (re-sorting costs a pass).
  const int axis = c->opt.axis >= 0 ? c->opt.axis : ls.uploaded_axis;
  if (axis >= 0 && !ls.kept.empty()) {
    size_t k = 0;
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (const uint8_t* v = ls.lookup(axis, nodes[i])) {
        out[slot[i]] = *v == 0 ? 1.0f : 0.0f;
        ++c->kept_hits;
      } else {
        nodes[k] = nodes[i], slot[k++] = slot[i];
      }
    }
    nodes.resize(k), slot.resize(k);
  }
  if (nodes.empty()) return 0;
  std::string why;
  if (!ls.built && !build_volume(c, light, &why)) return fail(c, why);
  const int max_dim =
      c->opt.max_page > 0 ? std::min(c->opt.max_page, c->gpu->max_dim()) : c->gpu->max_dim();
  sv::Plan plan = sv::plan_layers(nodes, max_dim, axis, 0.5 * double(ls.volume_triangles));
  auto view_it = ls.views.find(plan.axis);
  if (view_it == ls.views.end()) {
    // Prefer looking towards the light: the side faces then end behind few
    // layers (upload_sorted), instead of reaching infinity behind all.
    double mean = 0;
    for (const sv::Node& n : nodes) mean += n.n[plan.axis];
    mean /= double(nodes.size());
    const int toward = L[plan.axis] >= mean ? 1 : -1;
    view_it =
        ls.views.emplace(plan.axis, sv::choose_view(c->tris, L, plan.axis, c->opt.sign, toward))
            .first;
  }
  const sv::ViewDir& view = view_it->second;
  if (!view.ok)
    return fail(c, "no view direction along axis " + std::string(1, char('x' + plan.axis)) +
                       " passes clear of the scene's edges from light " + std::to_string(light) +
                       " (tried " + std::to_string(view.tried) + "); use --visibility embree");
  if (!upload_sorted(c, light, plan.axis, view.sign, &why)) return fail(c, why);
  for (sv::Tile& t : plan.tiles) {
    const double s_k = view.sign * double(t.layer) - 1e-3;
    t.triangles = uint32_t(std::upper_bound(ls.keys.begin(), ls.keys.end(), s_k,
                                            [](double a, double b) { return a > b; }) -
                           ls.keys.begin());
  }
  c->plan_ms += ms_since(t_plan) - (c->volume_ms - volume_before);
  c->layers += uint64_t(plan.layers);
  c->tiles_pixels += plan.pixels;
  // Nodes by page, to decode each page as it comes back.
  std::vector<std::vector<uint32_t>> by_page(size_t(plan.pages));
  for (uint32_t i = 0; i < nodes.size(); ++i)
    by_page[size_t(plan.tiles[plan.tile_of[i]].page)].push_back(i);
  const int B = sv::axis_b(plan.axis), C = sv::axis_c(plan.axis);
  const bool ok = c->gpu->render(
      light, plan, view,
      [&](int page, const uint8_t* stencil, int stride) {
        const auto t0 = std::chrono::steady_clock::now();
        for (uint32_t i : by_page[size_t(page)]) {
          const sv::Tile& t = plan.tiles[plan.tile_of[i]];
          const int x = t.px + nodes[i].n[B] - t.x0, y = t.py + nodes[i].n[C] - t.y0;
          // stencil = winding number mod 256: 0 = no opaque triangle between.
          out[slot[i]] = stencil[size_t(y) * stride + x] == 0 ? 1.0f : 0.0f;
        }
        for (const sv::Tile& t : plan.tiles) {
          if (t.page != page) continue;
          LightState::Kept k{t.x0, t.y0, t.w, t.h, std::vector<uint8_t>(size_t(t.w) * t.h)};
          for (int row = 0; row < t.h; ++row)
            std::copy_n(stencil + size_t(t.py + row) * stride + t.px, t.w,
                        &k.stencil[size_t(row) * t.w]);
          ls.kept[{plan.axis, t.layer}].push_back(std::move(k));
        }
        c->readback_ms += ms_since(t0);
      },
      &why);
  if (!ok) return fail(c, why);
  return 0;
}

int query(void* ctx, uint32_t light, const float* points, uint32_t count, float* out) {
  return query_impl(static_cast<Context*>(ctx), light, points, nullptr, count, out);
}

int query_nodes(void* ctx, uint32_t light, const float* points, const int32_t* nodes,
                uint32_t count, float* out) {
  if (count && !nodes) return fail(static_cast<Context*>(ctx), "query_nodes: nodes is NULL");
  return query_impl(static_cast<Context*>(ctx), light, points, nodes, count, out);
}

const char* last_error(void* ctx) {
  return ctx ? static_cast<Context*>(ctx)->error.c_str() : g_create_error.c_str();
}

const char* stats_json(void* ctx) {
  auto* c = static_cast<Context*>(ctx);
  const sv::RenderStats& r = c->gpu->stats();
  const vk::Device& d = c->gpu->device();
  uint64_t vt = 0, se = 0, cop = 0;
  std::string views;
  for (size_t l = 0; l < c->light_state.size(); ++l) {
    const LightState& ls = c->light_state[l];
    vt += ls.volume_triangles, se += ls.silhouette_edges, cop += ls.coplanar_skipped;
    for (const auto& [axis, v] : ls.views) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "%s{\"light\": %zu, \"axis\": \"%c\", \"sign\": %d, \"shear\": [%g, %g], "
                    "\"far_count\": %d}",
                    views.empty() ? "" : ", ", l, char('x' + axis), v.sign, v.shear[0], v.shear[1],
                    v.far_count);
      views += buf;
    }
  }
  char buf[1536];
  std::snprintf(
      buf, sizeof buf,
      "{\"device\": \"%s\", \"subpixel_bits\": %u, \"depth_format\": \"%s\", \"volume\": \"%s\", "
      "\"queries\": %llu, "
      "\"nodes\": %llu, \"layers_rendered\": %llu, \"tiles\": %llu, \"tile_pixels\": %llu, "
      "\"passes\": %llu, \"volume_triangles\": %llu, \"silhouette_edges\": %llu, "
      "\"coplanar_skipped\": %llu, \"transparent_triangles_ignored\": %llu, "
      "\"triangles_drawn\": %llu, \"gpu_ms\": %.3f, \"gpu_timestamps\": %s, \"copy_ms\": %.3f, "
      "\"readback_ms\": %.3f, \"submit_wait_ms\": %.3f, \"volume_build_ms\": %.3f, "
      "\"silhouette_ms\": %.3f, \"kept_hits\": %llu, "
      "\"plan_ms\": %.3f, \"validation\": %s, \"validation_messages\": %llu, ",
      json_escape(d.name).c_str(), d.props.limits.subPixelPrecisionBits,
      vk::format_name(d.depth_format), c->volume_kind.c_str(), (unsigned long long)c->queries,
      (unsigned long long)c->nodes, (unsigned long long)c->layers, (unsigned long long)r.tiles,
      (unsigned long long)c->tiles_pixels, (unsigned long long)r.passes, (unsigned long long)vt,
      (unsigned long long)se, (unsigned long long)cop, (unsigned long long)c->transparent_ignored,
      (unsigned long long)r.draws_triangles, r.gpu_ms, d.timestamps ? "true" : "false", r.copy_ms,
      c->readback_ms, r.submit_wait_ms, c->volume_ms, c->silhouette_ms,
      (unsigned long long)c->kept_hits, c->plan_ms, d.validation ? "true" : "false",
      (unsigned long long)d.validation_messages());
  c->stats = std::string(buf) + "\"first_validation_messages\": \"" +
             json_escape(d.first_messages()) + "\", \"views\": [" + views + "]}";
  return c->stats.c_str();
}

// The keys parse_options takes (README.md, "Options", says more of each).
const lmm_option_desc kOptions[] = {
    {"validation", "0|1", "0 (1 if LMM_VK_VALIDATION=1)", "Vulkan validation layers",
     LMM_HOST_SETTING_NONE},
    {"device", "text", "(first usable)", "prefer the device whose name contains the text",
     LMM_HOST_SETTING_NONE},
    {"format", "auto|d32s8|d24s8", "auto", "depth-stencil format", LMM_HOST_SETTING_NONE},
    {"volume", "auto|silhouette|triangles", "auto",
     "volume sides from silhouette edges or from every triangle", LMM_HOST_SETTING_NONE},
    {"axis", "auto|x|y|z", "auto", "force the view's axis (tests, hard cases)",
     LMM_HOST_SETTING_NONE},
    {"sign", "auto|+|-", "auto", "force the view's direction along the axis",
     LMM_HOST_SETTING_NONE},
    {"max_page", "int >= 1", "(device limit)", "pages at most this many pixels wide (tests)",
     LMM_HOST_SETTING_NONE},
};

const lmm_module_v1 kModule = {
    .abi_version = LMM_MODULE_ABI_VERSION,
    .struct_size = sizeof(lmm_module_v1),
    .name = "vk-shadowvolume",
    .version = "1.0.0",
    .description =
        "Stencil shadow volumes (z-fail, capped) per node layer on a headless Vulkan device",
    // Serial; opaque only (the host applies kt); see README.md.
    .capabilities = LMM_CAP_NODE_INDICES,
    .probe = probe,
    .create = create,
    .destroy = destroy,
    .set_scene = set_scene,
    .query = query,
    .last_error = last_error,
    .stats_json = stats_json,
    .camera_depth = nullptr,
    .query_blockers = nullptr,
    .options = kOptions,
    .option_count = sizeof kOptions / sizeof kOptions[0],
    .alias = nullptr,
    .query_nodes = query_nodes,
};

}  // namespace

LMM_MODULE_DEFINE_ENTRY(kModule)

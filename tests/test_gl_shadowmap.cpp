// The gl-shadowmap module (LMM-SM) against the embree module: node
// visibility on the nodes method lmm really uses (>= 99.5% equal, every other
// node within one texel footprint of a shadow edge, checked with Embree rays
// from moved points), LMM images (PSNR >= 40 dB), the GL camera depth
// (primary hits equal at >= 99.9% of pixels, the rest on triangle edges),
// the scene 1e5 from the origin, a light whose nodes lie on cube-face
// boundaries and axes, and a clear error when EGL is unavailable. Tests that
// need GL report Skipped (LMM_SKIP_TEST) where the module's probe fails.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <glm/geometric.hpp>
#include <map>

#include "core/metrics.h"
#include "core/scene.h"
#include "pipeline/camera_depth.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/render.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

// The module's registry entry, or why it cannot run here.
const ModuleInfo* gl_module(std::string* why) {
  static ModuleRegistry reg({LMM_MODULE_DIR});
  for (const ModuleInfo& m : reg.modules())
    if (m.name == "gl-shadowmap") {
      if (!m.usable) *why = m.probe_message;
      return m.usable ? &m : nullptr;
    }
  *why = "the gl-shadowmap module was not built (no libepoxy)";
  return nullptr;
}

#define REQUIRE_GL()                                \
  std::string gl_why_;                              \
  const ModuleInfo* gl_info_ = gl_module(&gl_why_); \
  if (!gl_info_) LMM_SKIP_TEST("gl-shadowmap unusable: " + gl_why_)

constexpr int kMapSize = 1024;  // the module's default, passed explicitly

Scene benchmark(const std::string& name, int size, double h) {
  Scene s = load_scene(fs::path(LMM_SCENES_DIR) / (name + ".json"));
  s.camera.width = s.camera.height = size;
  s.render.method = "lmm";
  s.render.lightmesh.h = h;
  s.render.lightmesh.r_over_h = 2.1;
  return s;
}

// The nodes method lmm uses for the camera's primary hits, per light: the
// union of the interpolation sets (rule (2)) of the pixels that need light l.
std::vector<std::vector<glm::vec3>> used_nodes(const Scene& scene) {
  std::vector<KernelObject> objs = kernel_objects(scene);
  EmbreeKernel k(objs, 2);
  Tracer tracer(scene, k);
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule em(reg.select("embree", "test"), "");
  const double h = *scene.render.lightmesh.h, q = scene.render.lightmesh.r_over_h;
  const LightMeshGrid grid = lightmesh_grid_for(scene, h, h * q);
  em.set_scene(scene, float(h * 1e-4), &grid);
  LightMeshMethod method(scene, tracer, em, grid, q, true);
  HitBuffer hits = camera_depth_embree(scene, k, false, nullptr, nullptr);
  const std::vector<std::vector<glm::ivec3>> nodes = method.frame_nodes(hits);
  std::vector<std::vector<glm::vec3>> out(nodes.size());
  for (size_t l = 0; l < nodes.size(); ++l)
    for (const glm::ivec3& n : nodes[l]) out[l].push_back(glm::vec3(grid.position(n)));
  return out;
}

// The point at x's distance from L on the ray through the centre of x's
// shadow-map texel: the ray the map really sampled for x (the module's face
// frames, shadow_maps.h: face 2a + s looks along +-axis a).
glm::dvec3 texel_centre_point(glm::dvec3 L, glm::dvec3 x, int N) {
  static const double F[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                 {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  static const double U[6][3] = {{0, 1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
  static const double R[6][3] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0},
                                 {-1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};
  const glm::dvec3 p = x - L, a = glm::abs(p);
  const int ax = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
  const int f = 2 * ax + (p[ax] < 0.0 ? 1 : 0);
  const glm::dvec3 fw(F[f][0], F[f][1], F[f][2]), up(U[f][0], U[f][1], U[f][2]),
      rt(R[f][0], R[f][1], R[f][2]);
  const double u = glm::dot(rt, p) / a[ax], v = glm::dot(up, p) / a[ax];
  const double tx = std::clamp(std::floor((u * 0.5 + 0.5) * N), 0.0, N - 1.0);
  const double ty = std::clamp(std::floor((v * 0.5 + 0.5) * N), 0.0, N - 1.0);
  const glm::dvec3 dir = fw + ((tx + 0.5) * 2.0 / N - 1.0) * rt + ((ty + 0.5) * 2.0 / N - 1.0) * up;
  return L + glm::length(p) * glm::normalize(dir);
}

struct Agreement {
  size_t nodes = 0, agree = 0, explained = 0, gl_lit = 0;  // gl_lit: gl lit where embree is not
  std::string unexplained;                                 // the first few, for the log
  double share() const { return nodes ? double(agree) / double(nodes) : 1.0; }
};

// Opaque visibility (blocked = 0) of gl against embree for the nodes of light
// l; each disagreeing node is explained when Embree rays from points moved by
// up to one texel footprint (the texel diagonal at the node's distance) give
// both answers, i.e. a shadow edge lies within the footprint.
Agreement compare_nodes(const Scene& scene, VisibilityModule& gl, VisibilityModule& em, uint32_t l,
                        const std::vector<glm::vec3>& pts, int map_size) {
  Agreement a;
  a.nodes = pts.size();
  std::vector<float> vg(pts.size()), ve(pts.size());
  gl.query(l, pts.data(), pts.size(), vg.data());
  em.query(l, pts.data(), pts.size(), ve.data());
  const glm::dvec3 L(scene.lights[l].position);
  std::vector<size_t> bad;
  for (size_t i = 0; i < pts.size(); ++i) {
    if ((vg[i] > 0.0f) == (ve[i] > 0.0f))
      ++a.agree;
    else
      bad.push_back(i);
  }
  for (size_t i : bad) {
    a.gl_lit += vg[i] > 0.0f;
    const glm::dvec3 x(pts[i]);
    const glm::dvec3 w = glm::normalize(x - L);
    const double rho = std::sqrt(2.0) * 2.0 * glm::length(x - L) / map_size;
    const glm::dvec3 e1 = glm::normalize(
        glm::cross(w, std::abs(w.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0)));
    const glm::dvec3 e2 = glm::cross(w, e1);
    std::vector<glm::vec3> moved;
    for (double s : {0.01, 0.1, 0.5, 1.0})
      for (int k = 0; k < 8; ++k) {
        const double th = k * M_PI / 4;
        moved.push_back(glm::vec3(x + s * rho * (std::cos(th) * e1 + std::sin(th) * e2)));
      }
    moved.push_back(glm::vec3(x + rho * w));
    moved.push_back(glm::vec3(x - rho * w));
    moved.push_back(glm::vec3(texel_centre_point(L, x, map_size)));
    std::vector<float> vm(moved.size());
    em.query(l, moved.data(), moved.size(), vm.data());
    bool edge = false;
    for (float v : vm) edge |= (v > 0.0f) != (ve[i] > 0.0f);
    if (edge) {
      ++a.explained;
    } else if (a.unexplained.size() < 600) {
      a.unexplained += fmt::format("light {} node ({:.4f}, {:.4f}, {:.4f}) gl {} embree {}; ", l,
                                   x.x, x.y, x.z, vg[i], ve[i]);
    }
  }
  return a;
}

// Returns the gl module's statistics. `options` are appended to size=N
// (edge_rays is on by default: exact rays for nodes beside a shadow edge).
Json check_node_agreement(const Scene& scene, double min_share = 0.995, int map_size = kMapSize,
                          const std::string& options = "") {
  const auto nodes = used_nodes(scene);
  std::string why;
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule gl(reg.select("gl-shadowmap", "test"),
                      fmt::format("size={}{}", map_size, options.empty() ? "" : "," + options));
  VisibilityModule em(reg.select("embree", "test"), "");
  const double h = *scene.render.lightmesh.h;
  const LightMeshGrid grid = lightmesh_grid_for(scene, h, h * scene.render.lightmesh.r_over_h);
  gl.set_scene(scene, float(h * 1e-4), &grid);
  em.set_scene(scene, float(h * 1e-4), &grid);
  size_t total = 0;
  for (uint32_t l = 0; l < scene.lights.size(); ++l) {
    Agreement a = compare_nodes(scene, gl, em, l, nodes[l], map_size);
    total += a.nodes;
    INFO("light " << l << ": " << a.nodes << " nodes, " << a.agree << " agree ("
                  << 100.0 * a.share() << "%), " << a.gl_lit << " lit by gl only, " << a.explained
                  << " of " << a.nodes - a.agree << " others beside a shadow edge; "
                  << a.unexplained);
    REQUIRE(a.nodes > 100);
    REQUIRE(a.share() >= min_share);
    REQUIRE(a.explained == a.nodes - a.agree);
  }
  REQUIRE(total > 0);
  return gl.stats();
}

RenderResult render_with(Scene s, const std::string& visibility,
                         const std::string& depth = "embree", const std::string& options = "") {
  s.render.visibility = visibility;
  s.render.camera_depth = depth;
  RenderOptions opt;
  opt.threads = 2;
  opt.module_search = {LMM_MODULE_DIR};
  opt.module_options = options;
  return render(s, opt);
}

// Floor, boxes, a tilted plate and a glass block; two lights. `offset` moves
// everything (the scene 1e5 from the origin).
fs::path small_scene(const TempDir& d, glm::dvec3 offset, int size, bool glass = true) {
  write_quad_obj(d / "floor.obj", 10.0);
  write_box_obj(d / "a.obj", {-1.3, 0.0, -0.7}, {0.4, 1.1, 0.9});
  write_box_obj(d / "b.obj", {1.1, 0.3, -2.0}, {2.2, 2.4, -0.6});
  write_box_obj(d / "g.obj", {2.0, 0.2, 1.5}, {3.0, 1.2, 2.5});
  const Json t = {{{"translate", {offset.x, offset.y, offset.z}}}};
  const Json tb = {{{"rotate_deg", {0, 23, 7}}}, {{"translate", {offset.x, offset.y, offset.z}}}};
  const glm::dvec3 eye = glm::dvec3(0.5, 7, 9) + offset, at = glm::dvec3(0.2, 0, 0) + offset;
  const glm::dvec3 l0 = glm::dvec3(2.3, 6.1, 1.7) + offset,
                   l1 = glm::dvec3(-3.1, 4.9, -2.2) + offset;
  Json objs = {{{"mesh", "floor.obj"}, {"transform", t}, {"material", {{"kd", 0.8}}}},
               {{"mesh", "a.obj"}, {"transform", t}, {"material", {{"kd", {0.7, 0.3, 0.2}}}}},
               {{"mesh", "b.obj"}, {"transform", tb}, {"material", {{"kd", {0.2, 0.5, 0.7}}}}}};
  if (glass)
    objs.push_back({{"mesh", "g.obj"},
                    {"transform", t},
                    {"material", {{"kd", 0.0}, {"kt", 0.7}, {"ior", 1.0}}}});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {eye.x, eye.y, eye.z}},
           {"look_at", {at.x, at.y, at.z}},
           {"fov_y_deg", 50},
           {"width", size},
           {"height", size}}},
         {"ambient", 0.1},
         {"lights",
          {{{"type", "point"}, {"position", {l0.x, l0.y, l0.z}}, {"intensity", 0.7}},
           {{"type", "point"}, {"position", {l1.x, l1.y, l1.z}}, {"intensity", 0.5}}}},
         {"objects", objs},
         {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.25}, {"r_over_h", 2.1}}}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

ImageErrors lmm_image_errors(const Scene& s, const std::string& options = "") {
  RenderResult e = render_with(s, "embree");
  RenderResult g = render_with(s, "gl-shadowmap", "embree", options);
  REQUIRE(g.stats.extra["lightmesh"]["module"] == "gl-shadowmap");
  return compare_images(e.image, g.image);
}

// Camera depth by the module against Embree: ids equal at >= 99.9% of the
// pixels; each other pixel lies on a triangle edge (the Embree hit or the GL
// hit within kEdgePx pixels of its triangle's border), on a silhouette, or
// on two coplanar triangles met at the same t.
constexpr double kEdgePx = 0.05;
void check_camera_depth(const Scene& scene) {
  std::vector<KernelObject> objs = kernel_objects(scene);
  EmbreeKernel k(objs, 2);
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule gl(reg.select("gl", "test"), "");
  gl.set_scene(scene, 0.0f);
  const HitBuffer a = camera_depth_embree(scene, k, false, nullptr, nullptr);
  ModuleDepthStats ds;
  const HitBuffer b = camera_depth_module(scene, gl, k, &ds);
  size_t same = 0, hit = 0, off_edge = 0, ties = 0;
  double worst_t = 0;
  std::string log;
  // The hit's distance to its triangle's nearest edge, in pixels at its
  // distance (world distance over the pixel's footprint; a slanted triangle's
  // screen distance is smaller still).
  const double pix = 2.0 * std::tan(scene.camera.fov_y_deg * M_PI / 360.0) / scene.camera.height;
  auto edge_dist = [&](const RayHitRecord& h) {
    const Object& o = scene.objects[h.object];
    const glm::u32vec3 T = o.triangles[h.prim];
    const glm::dvec3 v[3] = {o.positions[T.x], o.positions[T.y], o.positions[T.z]};
    const double A2 = glm::length(glm::cross(v[1] - v[0], v[2] - v[0]));
    const double bary[3] = {1.0 - h.u - h.v, h.u, h.v};
    double d = 1e30;
    for (int j = 0; j < 3; ++j)
      d = std::min(d, bary[j] * A2 / glm::length(v[(j + 2) % 3] - v[(j + 1) % 3]));
    return d / (h.t * pix);
  };
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const size_t i = size_t(y) * a.width + x;
      const RayHitRecord &e = a.at(x, y), &g = b.at(x, y);
      hit += e.hit();
      if (e.object == g.object && (!e.hit() || e.prim == g.prim)) {
        ++same;
        if (e.hit()) worst_t = std::max(worst_t, double(std::abs(e.t - g.t) / e.t));
        continue;
      }
      // On an edge: one of the two hits within 1e-3 of its triangle's border
      // (in barycentric units), or one side missing (a silhouette).
      const bool edge = !e.hit() || !g.hit() || std::min(edge_dist(e), edge_dist(g)) < kEdgePx;
      // Or a depth tie: two coplanar overlapping triangles (park's chute beams
      // overlap at their joints) both met at the same t; either is first.
      const bool tie = e.hit() && g.hit() && std::abs(e.t - g.t) <= 1e-5f * e.t;
      ties += !edge && tie;
      if (!edge && !tie) {
        ++off_edge;
        if (log.size() < 500)
          log += fmt::format(
              "pixel {}: embree {}/{} t {:.7g} {:.4f} px from an edge, gl {}/{} t {:.7g} {:.4f} "
              "px; ",
              i, e.object, e.prim, e.t, edge_dist(e), g.object, g.prim, g.t, edge_dist(g));
      }
    }
  const size_t pixels = size_t(a.width) * a.height;
  const double share = double(same) / double(pixels);
  INFO(same << " of " << pixels << " pixels equal (" << 100 * share << "%), " << hit << " hit; "
            << ties << " others are depth ties; fallback rays " << ds.fallback
            << "; worst relative t " << worst_t << "; " << log);
  REQUIRE(hit > pixels / 4);
  REQUIRE(share >= 0.999);
  REQUIRE(off_edge == 0);
  REQUIRE(worst_t < 1e-4);  // t rebuilt in double from the ray: Embree's float t to ~1e-6
}

}  // namespace

TEST_CASE("gl: the probe names the OpenGL renderer and version", "[gl]") {
  REQUIRE_GL();
  INFO(gl_info_->probe_message);
  REQUIRE_THAT(gl_info_->probe_message,
               Contains("OpenGL 4.") && Contains(" on ") && Contains("(EGL "));
  REQUIRE(gl_info_->capabilities & LMM_CAP_CAMERA_DEPTH);
  REQUIRE_FALSE(gl_info_->capabilities & LMM_CAP_TRANSPARENT_OCCLUDERS);
}

TEST_CASE("gl: without EGL the renderer says why, suggests embree and exits non-zero",
          "[gl][errors]") {
  // glvnd finds no vendor library: no EGL display can be had at all.
  TempDir d("glnoegl");
  const fs::path scene = small_scene(d, glm::dvec3(0.0), 16);
  std::string err;
  const std::string env = "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent ";
  const int rc = std::system(fmt::format("{}{} render {} -o {} --visibility gl-shadowmap -q 2>{}",
                                         env, LMM_BINARY, scene.string(), (d / "out.png").string(),
                                         (d / "err.txt").string())
                                 .c_str());
  err = read_text(d / "err.txt");
  INFO(err);
  REQUIRE(rc != 0);
  REQUIRE_THAT(err, Contains("--visibility gl-shadowmap") && Contains("unusable") &&
                        Contains("EGL") && Contains("--visibility embree"));
  REQUIRE_FALSE(fs::exists(d / "out.png"));
  const int rc2 =
      std::system(fmt::format("{}{} render {} -o {} --camera-depth gl -q 2>{}", env, LMM_BINARY,
                              scene.string(), (d / "out.png").string(), (d / "err.txt").string())
                      .c_str());
  err = read_text(d / "err.txt");
  REQUIRE(rc2 != 0);
  INFO(err);
  REQUIRE_THAT(err, Contains("--camera-depth gl") && Contains("--camera-depth embree"));
}

TEST_CASE("gl: node visibility equals embree's on a small scene with glass", "[gl]") {
  REQUIRE_GL();
  TempDir d("glsmall");
  check_node_agreement(load_scene(small_scene(d, glm::dvec3(0.0), 64)));
}

// Gazebo and park: the issue asks >= 99.5%; with the edge rays all nodes
// agree here, so the tests ask 99.9% (the map alone, edge_rays=0, gives
// 99.52-99.61% and fails them).
TEST_CASE("gl: node visibility equals embree's on gazebo", "[gl]") {
  REQUIRE_GL();
  check_node_agreement(benchmark("gazebo", 96, 1.0), 0.999);
}

TEST_CASE("gl: node visibility equals embree's on park", "[gl]") {
  REQUIRE_GL();
  check_node_agreement(benchmark("park", 96, 1.0), 0.999);
}

// Garden's foliage is made of leaves smaller than a texel footprint (0.1 at
// the light's distance with 1024^2 faces), which the map samples only at
// texel centres: the map alone (edge_rays=0) gives ~96.3-96.6% equal. The
// edge rays (default) re-test the nodes beside a shadow edge in the map.
TEST_CASE("gl: node visibility equals embree's on garden (edge rays)", "[gl]") {
  REQUIRE_GL();
  const Json st = check_node_agreement(benchmark("garden", 96, 1.0));
  INFO(st.dump());
  REQUIRE(st["edge_rays_enabled"] == true);
  REQUIRE(st["shadow"]["edge_rays"].get<uint64_t>() > 0);
  REQUIRE(st["shadow"]["edge_rays"].get<uint64_t>() <
          st["shadow"]["nodes_looked_up"].get<uint64_t>() / 2);
}

TEST_CASE("gl: the module ignores glass and the host's pass brings it back", "[gl]") {
  REQUIRE_GL();
  TempDir d("glglass");
  const Scene s = load_scene(small_scene(d, glm::dvec3(0.0), 64));
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule gl(reg.select("gl-shadowmap", "test"), "");
  VisibilityModule em(reg.select("embree", "test"), "");
  gl.set_scene(s, 1e-5f);
  em.set_scene(s, 1e-5f);
  // Nodes on the floor in the glass block's shadow from light 0 at (2.3, 6.1, 1.7).
  std::vector<glm::vec3> pts;
  for (double x = 2.0; x < 4.0; x += 0.05) pts.push_back({float(x), 0.05f, 2.3f});
  std::vector<float> vg(pts.size()), ve(pts.size());
  gl.query(0, pts.data(), pts.size(), vg.data());
  em.query(0, pts.data(), pts.size(), ve.data());
  int behind_glass = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (ve[i] > 0.0f && ve[i] < 1.0f) {
      ++behind_glass;
      REQUIRE(vg[i] == 1.0f);  // kt > 0 objects are not in the map
    }
  REQUIRE(behind_glass > 5);
  // The images: the host multiplies kt in for the nodes the module calls lit.
  ImageErrors e = lmm_image_errors(s);
  INFO("psnr " << e.psnr << " dB, max " << e.max_abs);
  REQUIRE(e.psnr >= 40.0);
}

TEST_CASE("gl: LMM images with gl-shadowmap match LMM-embree on the benchmark scenes", "[gl]") {
  REQUIRE_GL();
  for (const char* name : {"gazebo", "park", "garden"}) {
    for (double h : {1.0, 2.0}) {
      ImageErrors e = lmm_image_errors(benchmark(name, 96, h));
      INFO(name << " h=" << h << ": psnr " << e.psnr << " dB, max " << e.max_abs);
      REQUIRE(e.psnr >= 40.0);
    }
  }
}

TEST_CASE("gl: lookup=gpu gives the lookup=cpu answers", "[gl]") {
  REQUIRE_GL();
  const Scene s = benchmark("gazebo", 64, 1.0);
  const auto nodes = used_nodes(s);
  ModuleRegistry reg({LMM_MODULE_DIR});
  // edge_rays=0: the map's answer on both sides (the GPU lookup has no edge rays).
  VisibilityModule cpu(reg.select("gl-shadowmap", "test"), "lookup=cpu,edge_rays=0");
  VisibilityModule gpu(reg.select("gl-shadowmap", "test"), "lookup=gpu");
  cpu.set_scene(s, 1e-4f);
  gpu.set_scene(s, 1e-4f);
  for (uint32_t l = 0; l < s.lights.size(); ++l) {
    std::vector<float> a(nodes[l].size()), b(nodes[l].size());
    cpu.query(l, nodes[l].data(), a.size(), a.data());
    gpu.query(l, nodes[l].data(), b.size(), b.data());
    size_t same = 0;
    for (size_t i = 0; i < a.size(); ++i) same += a[i] == b[i];
    INFO("light " << l << ": " << same << " of " << a.size() << " equal");
    // Float (GPU) against double (CPU) texel coordinates: a node exactly on
    // a texel border may pick the neighbour.
    REQUIRE(double(same) >= 0.9995 * double(a.size()));
  }
  REQUIRE(gpu.stats()["lookup"] == "gpu");
  REQUIRE(cpu.stats()["shadow"]["edge_rays"] == 0);
  REQUIRE(gpu.stats()["edge_rays_enabled"] == false);
}

TEST_CASE("gl: camera depth equals Embree's primary hits on the benchmark scenes", "[gl]") {
  REQUIRE_GL();
  for (const char* name : {"gazebo", "park", "garden"}) {
    INFO(name);
    check_camera_depth(benchmark(name, 256, 2.0));
  }
}

TEST_CASE("gl: --camera-depth gl renders the embree image and statistics name the GL work",
          "[gl][cli]") {
  REQUIRE_GL();
  TempDir d("glcli");
  const fs::path scene = small_scene(d, glm::dvec3(0.0), 48);
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --visibility gl-shadowmap --camera-depth gl "
                              "--module-options size=512 --stats-json {} -q",
                              scene.string(), (d / "gl.pfm").string(), (d / "s.json").string()),
                  &err) == 0);
  INFO(err);
  REQUIRE(run_lmm(fmt::format("render {} -o {} -q", scene.string(), (d / "em.pfm").string()),
                  &err) == 0);
  const ImageErrors e = compare_images(read_image(d / "em.pfm"), read_image(d / "gl.pfm"));
  INFO("psnr " << e.psnr);
  REQUIRE(e.psnr >= 40.0);
  const Json st = Json::parse(read_text(d / "s.json"));
  INFO(st.dump(1));
  const Json& ms = st["lightmesh"]["module_stats"];
  REQUIRE_THAT(ms["renderer"].get<std::string>(), Contains("OpenGL"));
  REQUIRE(ms["map_size"] == 512);
  REQUIRE(ms["shadow"]["faces_rendered"].get<int>() >= 1);
  REQUIRE(ms["shadow"]["nodes_looked_up"].get<int>() > 100);
  REQUIRE(ms["shadow"]["gpu_ms"].get<double>() > 0.0);
  REQUIRE(ms["shadow"].contains("readback_ms"));
  REQUIRE(ms["shadow"].contains("edge_rays"));
  REQUIRE(ms["shadow"]["passes"].size() >= 1);
  REQUIRE(ms["camera"]["frames"] == 1);
  REQUIRE(st["camera_depth"]["module"] == "gl-shadowmap");
}

TEST_CASE("hard.gl.far: 1e5 from the origin, gl agrees with embree as at the origin",
          "[gl][hard]") {
  REQUIRE_GL();
  TempDir d("glfar");
  const Scene s = load_scene(small_scene(d, glm::dvec3(1e5, -1e5, 1e5), 64));
  check_node_agreement(s);
  check_camera_depth(s);
  ImageErrors e = lmm_image_errors(s);
  INFO("psnr " << e.psnr << " dB");
  REQUIRE(e.psnr >= 40.0);
}

TEST_CASE("hard.gl.seams: nodes on cube-face boundaries and along the axes, no seams",
          "[gl][hard]") {
  REQUIRE_GL();
  // The light sits on a lattice point; nodes on the lattice around it lie
  // exactly on the face boundaries (|x| = |y| and so on) and on the axes.
  TempDir d("glseam");
  write_box_obj(d / "room.obj", {-6, -6, -6}, {6, 6, 6});
  write_box_obj(d / "o1.obj", {1.5, 1.5, -0.5}, {2.5, 2.5, 0.5});     // across the +x/+y edge
  write_box_obj(d / "o2.obj", {-0.5, -0.5, 2.0}, {0.5, 0.5, 2.6});    // on the +z axis
  write_box_obj(d / "o3.obj", {-3.2, 2.8, -3.2}, {-2.6, 3.4, -2.6});  // a cube corner direction
  // Rods along z at 4 from the light, around the +x/+y face boundary (45
  // degrees): their shadows cross the seam between those two faces.
  std::vector<glm::dvec3> rv;
  std::vector<glm::u32vec3> rf;
  for (double deg : {40.0, 43.0, 45.0, 47.5, 50.0}) {
    const double c = 4 * std::cos(deg * M_PI / 180), sn = 4 * std::sin(deg * M_PI / 180);
    const uint32_t b = uint32_t(rv.size());
    for (int k = 0; k < 8; ++k)
      rv.push_back({c + (k & 1 ? 0.06 : -0.06), sn + (k & 2 ? 0.06 : -0.06), k & 4 ? 3.0 : -3.0});
    const uint32_t q[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                               {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
    for (const auto& t : q) rf.push_back({b + t[0], b + t[1], b + t[2]});
  }
  write_obj(d / "rods.obj", rv, rf);
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 0, 5}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 60},
           {"width", 8},
           {"height", 8}}},
         {"lights", {{{"type", "point"}, {"position", {0, 0, 0}}, {"intensity", 1}}}},
         {"objects",
          {{{"mesh", "room.obj"}},
           {{"mesh", "o1.obj"}},
           {{"mesh", "o2.obj"}},
           {{"mesh", "o3.obj"}},
           {{"mesh", "rods.obj"}}}}};
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule gl(reg.select("gl-shadowmap", "test"), "size=256");
  VisibilityModule em(reg.select("embree", "test"), "");
  gl.set_scene(s, 1e-4f);
  em.set_scene(s, 1e-4f);
  std::vector<glm::vec3> pts, diag;
  for (int k = -10; k <= 10; ++k)
    for (int jj = -10; jj <= 10; ++jj)
      for (int i = -10; i <= 10; ++i) {
        if (!i && !jj && !k) continue;
        const glm::vec3 p = 0.5f * glm::vec3(i, jj, k);
        pts.push_back(p);
        const int a = std::abs(i), b = std::abs(jj), c = std::abs(k);
        const int m = std::max({a, b, c});
        if ((a == m) + (b == m) + (c == m) >= 2 || (a + b == 0) || (b + c == 0) || (a + c == 0))
          diag.push_back(p);  // on a face boundary or an axis
      }
  Agreement all = compare_nodes(s, gl, em, 0, pts, 256);
  INFO(all.nodes << " nodes, " << all.agree << " agree, " << all.explained << " beside an edge; "
                 << all.unexplained);
  REQUIRE(all.share() >= 0.995);
  REQUIRE(all.explained == all.nodes - all.agree);
  // Dense nodes on both sides of the +x/+y seam at distance 5, in the rods' shadows.
  for (double z = -2; z <= 2; z += 0.05)
    for (double t = 4.2; t <= 5.0; t += 0.02) {
      diag.push_back({5.0f, float(t), float(z)});
      diag.push_back({float(t), 5.0f, float(z)});
    }
  Agreement b = compare_nodes(s, gl, em, 0, diag, 256);
  INFO(b.nodes << " boundary/axis nodes, " << b.agree << " agree, " << b.explained
               << " beside an edge; " << b.unexplained);
  REQUIRE(b.nodes > 1000);
  REQUIRE(b.explained == b.nodes - b.agree);
  // No seams: with the occluders gone, every node in the room is lit.
  write_text(d / "empty.json", Json{{"format", "whitted-scene-1"},
                                    {"camera", j["camera"]},
                                    {"lights", j["lights"]},
                                    {"objects", {{{"mesh", "room.obj"}}}}}
                                   .dump());
  const Scene e = load_scene(d / "empty.json");
  gl.set_scene(e, 1e-4f);
  std::vector<float> v(pts.size());
  gl.query(0, pts.data(), pts.size(), v.data());
  size_t lit = 0;
  for (float x : v) lit += x == 1.0f;
  REQUIRE(lit == pts.size());
}

TEST_CASE("gl: --camera-depth with a module lacking the capability is a clear error",
          "[gl][errors][cli]") {
  TempDir d("glnocap");
  const fs::path scene = small_scene(d, glm::dvec3(0.0), 16);
  std::string err;
  const int rc = run_lmm(fmt::format("render {} -o {} --camera-depth reference -q", scene.string(),
                                     (d / "out.png").string()),
                         &err);
  INFO(err);
  REQUIRE(rc != 0);
  REQUIRE_THAT(err, Contains("--camera-depth reference") && Contains("has no camera-depth stage") &&
                        Contains("--camera-depth embree"));
  REQUIRE_FALSE(fs::exists(d / "out.png"));
}

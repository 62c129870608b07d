// Module vk-shadowvolume (backends/vk_shadowvolume/): node visibility against
// the embree module on analytic scenes, the hard cases of the stencil count
// (hard.vk.*), the benchmark scenes, LMM images, the validation layer, and
// the probe's failure path. Every test is Skipped when the probe fails.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <glm/geometric.hpp>

#include "core/metrics.h"
#include "core/scene.h"
#include "pipeline/camera_depth.h"
#include "pipeline/lightmesh_method.h"
#include "pipeline/render.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;

namespace {

const char* kModule = "vk-shadowvolume";

bool vk_usable(std::string* why) {
  ModuleRegistry reg({LMM_MODULE_DIR});
  for (const ModuleInfo& m : reg.modules())
    if (m.name == kModule) {
      *why = m.probe_message;
      return m.usable;
    }
  *why = "the vk-shadowvolume module is not built here (no Vulkan headers or glslangValidator)";
  return false;
}

// Debian's vulkan-validationlayers: when installed, every test runs with it.
bool validation_installed() {
  return fs::exists("/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json");
}

std::string vk_options(const std::string& extra = "") {
  std::string o = validation_installed() ? "validation=1" : "";
  if (!extra.empty()) o += (o.empty() ? "" : ",") + extra;
  return o;
}

#define REQUIRE_VK()  \
  std::string vk_why; \
  if (!vk_usable(&vk_why)) LMM_SKIP_TEST(vk_why)

// The module's statistics after its work: no validation message.
void require_clean(VisibilityModule& vk) {
  Json s = vk.stats();
  INFO(s.dump());
  REQUIRE(s["validation"] == validation_installed());
  REQUIRE(s["validation_messages"] == 0);
}

struct Agreement {
  size_t nodes = 0, disagree = 0, unexplained = 0, shadowed = 0;
  Json stats;
};

// Queries both modules for `nodes` of each light; a disagreement is
// explained only when embree itself flips within `delta` of the node (the
// node lies within delta of a shadow-volume face).
Agreement compare(const Scene& scene, const LightMeshGrid& grid,
                  const std::vector<std::vector<glm::ivec3>>& nodes, const std::string& options,
                  double delta) {
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule ref(reg.select("embree", "test"), "");
  VisibilityModule vk(reg.select(kModule, "test"), vk_options(options));
  ref.set_scene(scene, 1e-6f, &grid);
  vk.set_scene(scene, 1e-6f, &grid);
  Agreement a;
  for (size_t l = 0; l < nodes.size(); ++l) {
    std::vector<glm::vec3> pts;
    for (glm::ivec3 n : nodes[l]) pts.push_back(glm::vec3(grid.position(n)));
    std::vector<float> e(pts.size()), v(pts.size());
    ref.query(uint32_t(l), pts.data(), pts.size(), e.data());
    vk.query(uint32_t(l), pts.data(), pts.size(), v.data());
    for (size_t i = 0; i < pts.size(); ++i) {
      ++a.nodes;
      const bool lit_e = e[i] > 0.0f, lit_v = v[i] > 0.0f;  // kt: the host's business
      a.shadowed += !lit_e;
      if (lit_e == lit_v) continue;
      ++a.disagree;
      bool flips = false;
      for (int ax = 0; ax < 3 && !flips; ++ax)
        for (double sgn : {-1.0, 1.0}) {
          glm::dvec3 p = grid.position(nodes[l][i]);
          p[ax] += sgn * delta;
          const glm::vec3 q(p);
          float o = 0;
          ref.query(uint32_t(l), &q, 1, &o);
          flips |= (o > 0.0f) != lit_e;
        }
      if (!flips) {
        ++a.unexplained;
        if (a.unexplained <= 5)
          WARN("light " << l << " node " << nodes[l][i].x << "," << nodes[l][i].y << ","
                        << nodes[l][i].z << ": embree " << e[i] << ", vk " << v[i]);
      }
    }
  }
  a.stats = vk.stats();
  require_clean(vk);
  return a;
}

// Every node of the grid, for each light.
std::vector<std::vector<glm::ivec3>> all_nodes(const Scene& s, const LightMeshGrid& g) {
  std::vector<glm::ivec3> n;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) n.push_back({i, j, k});
  return std::vector<std::vector<glm::ivec3>>(s.lights.size(), n);
}

Json scene_json(const Json& objects, const Json& lights) {
  return Json{{"format", "whitted-scene-1"},
              {"camera",
               {{"eye", {0.3, 9, 6}},
                {"look_at", {0, 0, 0}},
                {"fov_y_deg", 60},
                {"width", 32},
                {"height", 32}}},
              {"ambient", 0.1},
              {"lights", lights},
              {"objects", objects},
              {"render", {{"method", "lmm"}, {"lightmesh", {{"h", 0.5}, {"r_over_h", 2.1}}}}}};
}

Json light_at(glm::dvec3 p) {
  return Json{{"type", "point"}, {"position", {p.x, p.y, p.z}}, {"intensity", 1}};
}

// Loads the scene and compares every node of a grid of step h over it.
Agreement compare_scene(const TempDir& d, const Json& j, double h, const std::string& options) {
  write_text(d / "scene.json", j.dump());
  Scene s = load_scene(d / "scene.json");
  const LightMeshGrid g = lightmesh_grid_for(s, h, 2.1 * h);
  return compare(s, g, all_nodes(s, g), options, 1e-4 * h);
}

void require_agreement(const Agreement& a) {
  INFO("nodes " << a.nodes << " shadowed " << a.shadowed << " disagree " << a.disagree
                << " unexplained " << a.unexplained << " stats " << a.stats.dump());
  REQUIRE(a.nodes > 1000);
  REQUIRE(a.shadowed > 50);  // the scene has shadow to get wrong
  REQUIRE(a.unexplained == 0);
}

}  // namespace

TEST_CASE("vk: the analytic scene (floor, box, plate, two lights) agrees with embree node by node",
          "[vk]") {
  REQUIRE_VK();
  TempDir d("vkbox");
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "box.obj", {-1.5, 0.0, -1.2}, {1.2, 2.0, 1.5});
  write_obj(d / "plate.obj", {{2, 3, -1}, {4, 3, -1}, {4, 3.2, 2}}, {{0, 1, 2}});
  const Json j = scene_json(
      Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "box.obj"}}, {{"mesh", "plate.obj"}}}),
      Json::array({light_at({3, 7, 1}), light_at({-4, 6, -2})}));
  for (const char* opt :
       {"", "format=d24s8", "volume=triangles", "axis=x", "axis=z,sign=-", "max_page=7"}) {
    INFO("options " << opt);
    Agreement a = compare_scene(d, j, 0.37, opt);
    require_agreement(a);
    // Small pages: layers cut into several tiles, spread over several passes.
    if (std::string(opt) == "max_page=7")
      REQUIRE(a.stats["passes"] > 2 * a.stats["layers_rendered"].get<int>() / 3);
  }
}

TEST_CASE("vk: side faces reach infinity (w = 0) under the orthographic view", "[vk]") {
  REQUIRE_VK();
  // A small triangle just below the light: its shadow widens with depth and
  // covers the far layers of a big grid; only the w = 0 vertices (clipped by
  // the x/y planes, depth clamped) put the side faces there.
  TempDir d("vkinf");
  write_quad_obj(d / "floor.obj", 30.0);
  write_obj(d / "tri.obj", {{-0.2, 9.5, -0.2}, {0.3, 9.5, -0.1}, {0.0, 9.5, 0.3}}, {{0, 1, 2}});
  const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "tri.obj"}}}),
                            Json::array({light_at({0, 10, 0})}));
  write_text(d / "scene.json", j.dump());
  Scene s = load_scene(d / "scene.json");
  const LightMeshGrid g = lightmesh_grid_for(s, 1.0, 2.1);
  // The nodes 5 to 9 units below the light: a shadow 10-19 times the triangle.
  std::vector<glm::ivec3> n;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j2 = 0; j2 < g.dims.y; ++j2)
      for (int i = 0; i < g.dims.x; ++i)
        if (g.position({i, j2, k}).y < 5.0) n.push_back({i, j2, k});
  for (const char* opt : {"axis=y,sign=+", "axis=y,sign=-", "axis=x"}) {
    INFO("options " << opt);
    Agreement a = compare(s, g, {n}, opt, 1e-4);
    INFO("shadowed " << a.shadowed << " stats " << a.stats.dump());
    REQUIRE(a.shadowed > 100);
    REQUIRE(a.unexplained == 0);
  }
}

TEST_CASE("hard.vk.apex_inside_volume: the camera end of every node ray is in a shadow volume",
          "[vk][hard]") {
  REQUIRE_VK();
  // A roof above the light and a floor below: looking down (axis y, sign -)
  // the camera at +infinity is inside the roof's volume and the far end of
  // the view (the ray from the light straight down) crosses the box's top and
  // bottom and the floor, so c(v) = 3; z-pass would be off everywhere.
  TempDir d("vkapex");
  write_quad_obj(d / "floor.obj", 6.0);
  write_quad_obj(d / "roof.obj", 9.0, 8.0);
  write_box_obj(d / "box.obj", {-1.0, 0.0, -1.0}, {1.0, 1.5, 1.0});
  const Json j = scene_json(
      Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "roof.obj"}}, {{"mesh", "box.obj"}}}),
      Json::array({light_at({0.4, 5, 0.3})}));
  for (const char* opt : {"axis=y,sign=-", "axis=y,sign=+", ""}) {
    INFO("options " << opt);
    Agreement a = compare_scene(d, j, 0.41, opt);
    require_agreement(a);
    if (std::string(opt) == "axis=y,sign=-") REQUIRE(a.stats["views"][0]["far_count"] == 3);
  }
}

TEST_CASE("hard.vk.light_inside_box: every view's far end is blocked, nothing outside is lit",
          "[vk][hard]") {
  REQUIRE_VK();
  TempDir d("vkinbox");
  write_quad_obj(d / "floor.obj", 5.0, -0.5);
  write_box_obj(d / "box.obj", {-1.0, 0.0, -1.0}, {1.0, 2.0, 1.0});
  const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "box.obj"}}}),
                            Json::array({light_at({0.1, 1.0, 0.2})}));
  for (const char* opt : {"", "axis=x,sign=-", "volume=triangles"}) {
    INFO("options " << opt);
    Agreement a = compare_scene(d, j, 0.33, opt);
    require_agreement(a);
    REQUIRE(a.stats["views"][0]["far_count"] == 1);
  }
}

TEST_CASE("hard.vk.open_mesh: a box without its top as occluder", "[vk][hard]") {
  REQUIRE_VK();
  TempDir d("vkopen");
  write_quad_obj(d / "floor.obj", 6.0);
  // Five faces of a box (the top at y = 2 missing), one mesh.
  std::vector<glm::dvec3> v = {{-1, 0.5, -1}, {1, 0.5, -1}, {1, 0.5, 1}, {-1, 0.5, 1},
                               {-1, 2, -1},   {1, 2, -1},   {1, 2, 1},   {-1, 2, 1}};
  std::vector<glm::u32vec3> f = {{0, 2, 1}, {0, 3, 2}, {0, 1, 5}, {0, 5, 4}, {1, 2, 6},
                                 {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  write_obj(d / "open.obj", v, f);
  const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "open.obj"}}}),
                            Json::array({light_at({0.6, 6, 0.2}), light_at({-3, 3, 2})}));
  for (const char* opt : {"", "volume=triangles"}) {
    INFO("options " << opt);
    require_agreement(compare_scene(d, j, 0.29, opt));
  }
}

TEST_CASE("hard.vk.non_manifold_edge: three fins on one edge", "[vk][hard]") {
  REQUIRE_VK();
  TempDir d("vknm");
  write_quad_obj(d / "floor.obj", 6.0);
  // The edge (0, 1, -1) - (0, 1, 1) shared by three quads (six triangles).
  std::vector<glm::dvec3> v = {{0, 1, -1},  {0, 1, 1},  {1.5, 1, -1},  {1.5, 1, 1},
                               {-1, 2, -1}, {-1, 2, 1}, {-0.5, 3, -1}, {-0.5, 3, 1}};
  std::vector<glm::u32vec3> f = {{0, 1, 3}, {0, 3, 2}, {0, 4, 5}, {0, 5, 1}, {0, 6, 7}, {0, 7, 1}};
  write_obj(d / "fins.obj", v, f);
  const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "fins.obj"}}}),
                            Json::array({light_at({0.7, 6, 0.4}), light_at({-3, 4, -2})}));
  for (const char* opt : {"", "volume=triangles"}) {
    INFO("options " << opt);
    require_agreement(compare_scene(d, j, 0.31, opt));
  }
}

TEST_CASE("hard.vk.light_coplanar_face: the light in the plane of a box's top and side",
          "[vk][hard]") {
  REQUIRE_VK();
  TempDir d("vkcop");
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "box.obj", {-1.0, 0.0, -1.0}, {1.0, 2.0, 1.0});
  // y = 2 holds the top face, x = 1 the +x face.
  const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "box.obj"}}}),
                            Json::array({light_at({1.0, 2.0, 3.0}), light_at({-3.0, 2.0, 0.5})}));
  for (const char* opt : {"", "volume=triangles"}) {
    INFO("options " << opt);
    Agreement a = compare_scene(d, j, 0.37, opt);
    require_agreement(a);
    REQUIRE(a.stats["coplanar_skipped"] > 0);
  }
}

TEST_CASE("hard.vk.node_inside_occluder: nodes inside closed boxes are in shadow", "[vk][hard]") {
  REQUIRE_VK();
  TempDir d("vkinside");
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "box.obj", {-2.0, 0.0, -2.0}, {2.0, 3.0, 2.0});
  write_box_obj(d / "box2.obj", {2.5, 1.0, -1.0}, {4.0, 2.5, 1.0});
  const Json j = scene_json(
      Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "box.obj"}}, {{"mesh", "box2.obj"}}}),
      Json::array({light_at({0.5, 7, 0.5})}));
  write_text(d / "scene.json", j.dump());
  Scene s = load_scene(d / "scene.json");
  const LightMeshGrid g = lightmesh_grid_for(s, 0.35, 0.35 * 2.1);
  std::vector<glm::ivec3> inside;
  const auto every = all_nodes(s, g);
  for (const auto& n : every[0]) {
    const glm::dvec3 p = g.position(n);
    if (std::abs(p.x) < 2 && p.y > 0 && p.y < 3 && std::abs(p.z) < 2) inside.push_back(n);
  }
  REQUIRE(inside.size() > 500);
  for (const char* opt : {"", "volume=triangles"}) {
    INFO("options " << opt);
    Agreement a = compare(s, g, {inside}, opt, 1e-4 * 0.35);
    REQUIRE(a.shadowed == a.nodes);  // embree: all in shadow
    REQUIRE(a.unexplained == 0);
    REQUIRE(a.disagree == 0);
  }
}

namespace {

// The nodes lightmesh.fill asks for: the interpolation sets of every primary
// hit of a w x w camera, per light (those the light faces).
std::vector<std::vector<glm::ivec3>> used_nodes(const Scene& s, const LightMeshGrid& g, double q) {
  std::vector<KernelObject> objs = kernel_objects(s);
  EmbreeKernel k(objs, 2);
  Tracer tracer(s, k);
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule emb(reg.select("embree", "test"), "");
  emb.set_scene(s, 1e-5f, &g);
  LightMeshMethod m(s, tracer, emb, g, q, false);
  HitBuffer hits = camera_depth_embree(s, k, false, nullptr, nullptr);
  return m.frame_nodes(hits);
}

Scene benchmark_scene(const std::string& name, int size) {
  Scene s = load_scene(fs::path(LMM_SCENES_DIR) / (name + ".json"));
  s.camera.width = s.camera.height = size;
  return s;
}

}  // namespace

namespace {

// The rasterizer works in fixed point (subPixelPrecisionBits, 8 on lavapipe;
// a pixel is h here), so nodes very near a face may flip. Measured on the
// garden (2 of 4408 nodes, views along x and y): every disagreement lies
// within h/64 of a shadow boundary (some farther than h/128), not the 1e-4 h
// of exact geometry; the analytic scenes meet 1e-4 h. Disagreements farther
// than h/64 from every boundary are errors.
void benchmark_nodes(const char* name) {
  Scene s = benchmark_scene(name, 64);
  const double h = *s.render.lightmesh.h, q = s.render.lightmesh.r_over_h;
  const LightMeshGrid g = lightmesh_grid_for(s, h, h * q);
  const auto nodes = used_nodes(s, g, q);
  Agreement a = compare(s, g, nodes, "", h / 64.0);
  INFO(name << ": nodes " << a.nodes << " shadowed " << a.shadowed << " disagree " << a.disagree
            << " unexplained " << a.unexplained << " stats " << a.stats.dump());
  REQUIRE(a.stats["subpixel_bits"] >= 8);
  REQUIRE(a.nodes > 1000);
  REQUIRE(a.shadowed > 0);
  REQUIRE(double(a.disagree) <= 1e-3 * double(a.nodes));
  REQUIRE(a.unexplained == 0);
}

}  // namespace

TEST_CASE("vk: gazebo's used nodes agree with embree on >= 99.9%", "[vk][scenes]") {
  REQUIRE_VK();
  benchmark_nodes("gazebo");
}

TEST_CASE("vk: park's used nodes agree with embree on >= 99.9%", "[vk][scenes]") {
  REQUIRE_VK();
  benchmark_nodes("park");
}

TEST_CASE("vk: garden's used nodes agree with embree on >= 99.9%", "[vk][scenes]") {
  REQUIRE_VK();
  benchmark_nodes("garden");
}

namespace {

RenderResult render_with(Scene s, const std::string& module) {
  s.render.method = "lmm";
  s.render.visibility = module;
  RenderOptions opt;
  opt.threads = 2;
  opt.module_search = {LMM_MODULE_DIR};
  opt.module_options = module == kModule ? vk_options() : "";
  return render(s, opt);
}

void require_same_image(const Scene& s, const std::string& name) {
  RenderResult a = render_with(s, "embree");
  RenderResult b = render_with(s, kModule);
  const ImageErrors e = compare_images(a.image, b.image);
  INFO(name << ": psnr " << e.psnr << " rmse " << e.rmse << " stats "
            << b.stats.extra["lightmesh"].dump());
  REQUIRE(b.stats.extra["lightmesh"]["module"] == kModule);
  REQUIRE(b.stats.extra["lightmesh"]["module_stats"]["validation_messages"] == 0);
  REQUIRE(e.psnr >= 40.0);
}

}  // namespace

TEST_CASE("vk: LMM image of gazebo equals LMM-embree to >= 40 dB", "[vk][scenes]") {
  REQUIRE_VK();
  require_same_image(benchmark_scene("gazebo", 96), "gazebo");
}

TEST_CASE("vk: LMM image of park equals LMM-embree to >= 40 dB", "[vk][scenes]") {
  REQUIRE_VK();
  require_same_image(benchmark_scene("park", 96), "park");
}

TEST_CASE("vk: LMM image of garden equals LMM-embree to >= 40 dB", "[vk][scenes]") {
  REQUIRE_VK();
  require_same_image(benchmark_scene("garden", 96), "garden");
}

TEST_CASE("vk: glass is left to the host's kt pass: the LMM image equals LMM-embree",
          "[vk][scenes]") {
  REQUIRE_VK();
  TempDir d("vkglass");
  write_quad_obj(d / "floor.obj", 12.0);
  write_box_obj(d / "box.obj", {-1.5, 0.0, -1.2}, {1.2, 2.0, 1.5});
  write_box_obj(d / "glass.obj", {2.0, 0.2, 1.5}, {3.0, 1.2, 2.5});
  Json j = scene_json(Json::array({{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
                                   {{"mesh", "box.obj"}, {"material", {{"kd", 0.6}}}},
                                   {{"mesh", "glass.obj"},
                                    {"material", {{"kd", 0.0}, {"kt", 0.8}, {"ior", 1.5}}}}}),
                      Json::array({light_at({3, 7, 1}), light_at({-4, 6, -2})}));
  j["camera"]["width"] = j["camera"]["height"] = 64;
  write_text(d / "scene.json", j.dump());
  Scene s = load_scene(d / "scene.json");
  RenderResult b = render_with(s, kModule);
  REQUIRE(b.stats.extra["lightmesh"]["module_stats"]["transparent_triangles_ignored"] == 12);
  require_same_image(s, "glass");
  // The glass box's shadow reaches the floor: some nodes see kt-attenuated
  // light, so the host's pass is exercised, not bypassed.
  std::vector<KernelObject> objs = kernel_objects(s);
  EmbreeKernel k(objs, 1);
  int attenuated = 0;
  for (double x = 2.0; x < 4.5; x += 0.1)
    attenuated += k.transparent_transmittance({float(x), 0.05f, 2.0f}, s.lights[0].position) < 1.0f;
  REQUIRE(attenuated > 3);
}

TEST_CASE("vk: a failing probe gives a clear error naming embree and a non-zero exit",
          "[vk][errors]") {
  // Needs no device: Vulkan is made unavailable through the environment.
  TempDir d("vknoicd");
  write_quad_obj(d / "floor.obj", 4.0);
  write_text(d / "scene.json",
             scene_json(Json::array({{{"mesh", "floor.obj"}}}), Json::array({light_at({0, 5, 0})}))
                 .dump());
  const char* old_icd = std::getenv("VK_ICD_FILENAMES");
  const std::string saved = old_icd ? old_icd : "";
  setenv("VK_ICD_FILENAMES", "/nonexistent/icd.json", 1);
  setenv("VK_DRIVER_FILES", "/nonexistent/icd.json", 1);
  std::string err;
  const int rc =
      run_lmm("render " + (d / "scene.json").string() + " -o " + (d / "out.png").string() +
                  " --method lmm --visibility vk-shadowvolume",
              &err);
  if (old_icd)
    setenv("VK_ICD_FILENAMES", saved.c_str(), 1);
  else
    unsetenv("VK_ICD_FILENAMES");
  unsetenv("VK_DRIVER_FILES");
  INFO(err);
  std::string why;
  if (!vk_usable(&why) && why.find("not built") != std::string::npos) LMM_SKIP_TEST(why);
  REQUIRE(rc != 0);
  REQUIRE(err.find("vk-shadowvolume") != std::string::npos);
  REQUIRE(err.find("no Vulkan") != std::string::npos);
  REQUIRE(err.find("--visibility embree") != std::string::npos);
  REQUIRE(!fs::exists(d / "out.png"));
}

TEST_CASE("vk: bad options and points off the grid are errors with a message", "[vk][errors]") {
  REQUIRE_VK();
  ModuleRegistry reg({LMM_MODULE_DIR});
  REQUIRE_THROWS_WITH(VisibilityModule(reg.select(kModule, "test"), "axis=w"),
                      Catch::Contains("bad option \"axis=w\""));
  TempDir d("vkbad");
  write_quad_obj(d / "floor.obj", 4.0);
  write_text(d / "scene.json",
             scene_json(Json::array({{{"mesh", "floor.obj"}}}), Json::array({light_at({0, 5, 0})}))
                 .dump());
  Scene s = load_scene(d / "scene.json");
  VisibilityModule vk(reg.select(kModule, "test"), vk_options());
  REQUIRE_THROWS_WITH(vk.set_scene(s, 1e-5f, nullptr), Catch::Contains("no light-mesh grid"));
  const LightMeshGrid g = lightmesh_grid_for(s, 0.5, 1.05);
  vk.set_scene(s, 1e-5f, &g);
  glm::vec3 p = glm::vec3(g.position({1, 1, 1})) + glm::vec3(0.2f, 0, 0);
  float out = 0;
  REQUIRE_THROWS_WITH(vk.query(0, &p, 1, &out), Catch::Contains("not a light-mesh node"));
  require_clean(vk);
}

TEST_CASE("vk: the 8-bit stencil wraps: 256 crossings read as lit (the documented limit)", "[vk]") {
  REQUIRE_VK();
  // n horizontal squares stacked between the light and a column of nodes:
  // the segment node -> light crosses n triangles. 255 and 257 are shadow,
  // 256 wraps to 0 and reads as lit (README: Limits); embree says shadow.
  for (int n : {255, 256, 257}) {
    TempDir d("vkwrap");
    std::vector<glm::dvec3> v;
    std::vector<glm::u32vec3> f;
    for (int i = 0; i < n; ++i) {
      const double y = 3.0 + 2.0 * i / n;
      const unsigned b = unsigned(v.size());
      v.insert(v.end(), {{-1, y, -1}, {1, y, -1}, {1, y, 1}, {-1, y, 1}});
      f.push_back({b, b + 2, b + 1});
      f.push_back({b, b + 3, b + 2});
    }
    write_obj(d / "stack.obj", v, f);
    write_quad_obj(d / "floor.obj", 3.0);
    const Json j = scene_json(Json::array({{{"mesh", "floor.obj"}}, {{"mesh", "stack.obj"}}}),
                              Json::array({light_at({0.05, 8, 0.07})}));
    write_text(d / "scene.json", j.dump());
    Scene s = load_scene(d / "scene.json");
    const LightMeshGrid g = lightmesh_grid_for(s, 0.5, 1.05);
    // Nodes right under the stack's centre, between the floor and the stack:
    // their segments to the light cross each square once (one triangle).
    std::vector<glm::ivec3> under;
    const auto every = all_nodes(s, g);
    for (const auto& node : every[0]) {
      const glm::dvec3 p = g.position(node);
      if (std::abs(p.x) < 0.3 && std::abs(p.z) < 0.3 && p.y > 0.2 && p.y < 2.5)
        under.push_back(node);
    }
    REQUIRE(under.size() >= 4);
    ModuleRegistry reg({LMM_MODULE_DIR});
    VisibilityModule vk(reg.select(kModule, "test"), vk_options());
    vk.set_scene(s, 1e-6f, &g);
    std::vector<glm::vec3> pts;
    for (glm::ivec3 node : under) pts.push_back(glm::vec3(g.position(node)));
    std::vector<float> out(pts.size());
    vk.query(0, pts.data(), pts.size(), out.data());
    for (float o : out) {
      INFO("n = " << n);
      REQUIRE(o == (n == 256 ? 1.0f : 0.0f));
    }
    require_clean(vk);
  }
}

TEST_CASE(
    "hard.vk.far_from_origin: node indices from the host where floats cannot tell nodes apart",
    "[vk][hard]") {
  REQUIRE_VK();
  // 2e5 from the origin a float's step is 1/64: with h = 0.05 a node's float
  // coordinates are up to 0.3 h off the grid, beyond the module's 1e-2 h for
  // recovering (i, j, k) itself. With ABI 1.4's query_nodes the host passes
  // them, and the image is embree's.
  TempDir d("vkfar");
  write_quad_obj(d / "floor.obj", 4.0);
  write_box_obj(d / "box.obj", {-0.5, 0.8, -0.5}, {0.5, 1.0, 0.5});
  const double X = 2e5;
  Json j =
      scene_json(Json::array({{{"mesh", "floor.obj"}, {"transform", {{{"translate", {X, 0, 0}}}}}},
                              {{"mesh", "box.obj"}, {"transform", {{{"translate", {X, 0, 0}}}}}}}),
                 Json::array({light_at({X + 0.3, 3, 0.2})}));
  j["camera"]["eye"] = {X, 4, 6};
  j["camera"]["look_at"] = {X, 0, 0};
  j["render"]["lightmesh"]["h"] = 0.05;
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  ModuleRegistry reg({LMM_MODULE_DIR});
  REQUIRE(reg.select(kModule, "test").capabilities & LMM_CAP_NODE_INDICES);
  RenderResult b = render_with(s, kModule);
  REQUIRE(b.stats.extra["lightmesh"]["module_stats"]["nodes"].get<double>() > 1000);
  require_same_image(s, "far");
  // Without the indices (query, as a 1.3 module is asked) the same nodes are
  // refused: the case is real.
  VisibilityModule vk(reg.select(kModule, "test"), vk_options());
  const LightMeshGrid g = lightmesh_grid_for(s, 0.05, 2.1 * 0.05);
  vk.set_scene(s, float(g.h * 1e-4), &g);
  std::vector<glm::ivec3> nodes;
  std::vector<glm::vec3> pts;
  for (int i = 0; i < 64; ++i) {
    nodes.push_back(glm::ivec3(i, 3, 5));
    pts.push_back(glm::vec3(g.position(nodes.back())));
  }
  std::vector<float> out(pts.size());
  REQUIRE_NOTHROW(vk.query(0, pts.data(), pts.size(), out.data(), nodes.data()));
  REQUIRE_THROWS_WITH(vk.query(0, pts.data(), pts.size(), out.data()),
                      Catch::Matchers::Contains("is not a light-mesh node"));
}

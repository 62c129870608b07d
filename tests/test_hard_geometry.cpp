// Hard geometry cases (ctest -R '^hard\.'): coplanar overlapping triangles,
// zero-area triangles and non-finite vertices, open meshes and non-manifold
// edges as occluders.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <limits>

#include "core/embree/embree_kernel.h"
#include "core/error.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"
#include "tests/test_hard_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

Json base_scene(Json objects, int size, double h = 0.2) {
  return Json{{"format", "whitted-scene-1"},
              {"camera",
               {{"eye", {2.5, 3.5, 4}},
                {"look_at", {0, 0.3, 0}},
                {"fov_y_deg", 50},
                {"width", size},
                {"height", size}}},
              {"ambient", 0.1},
              {"lights",
               {{{"type", "point"}, {"position", {1.7, 4.3, 0.9}}, {"intensity", 0.7}},
                {{"type", "point"}, {"position", {-2.6, 3.1, 1.4}}, {"intensity", 0.5}}}},
              {"objects", objects},
              {"render", {{"method", "lmm"}, {"lightmesh", {{"h", h}}}}}};
}

bool same_bits(const Image& a, const Image& b) {
  return a.rgb.size() == b.rgb.size() &&
         std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0;
}

}  // namespace

// Two floor quads in the same plane with different colours, overlapping in
// part, and an occluder of two boxes sharing faces: which of two coplanar
// triangles a ray meets is a tie. The image must not depend on the thread
// count, the tile order, or the run: bit for bit (tolerance 0).
TEST_CASE("hard.coplanar: overlapping coplanar triangles render deterministically",
          "[hard][determinism]") {
  TempDir d("coplanar");
  write_quad_obj(d / "floor.obj", 3.0);
  write_obj(d / "patch.obj", {{-1, 0, -1}, {-1, 0, 2}, {2, 0, 2}, {2, 0, -1}},
            {{0, 1, 2}, {0, 2, 3}});
  write_box_obj(d / "a.obj", {-0.6, 0.0, -0.6}, {0.4, 1.0, 0.4});
  write_box_obj(d / "b.obj", {-0.6, 0.0, -0.6}, {0.4, 0.7, 0.9});  // shares 3 faces' planes with a
  const Json j = base_scene({{{"mesh", "floor.obj"}, {"material", {{"kd", 0.8}}}},
                             {{"mesh", "patch.obj"}, {"material", {{"kd", {0.2, 0.7, 0.3}}}}},
                             {{"mesh", "a.obj"}, {"material", {{"kd", {0.8, 0.3, 0.2}}}}},
                             {{"mesh", "b.obj"}, {"material", {{"kd", {0.2, 0.3, 0.9}}}}}},
                            67);  // not a multiple of the tile or block size
  for (const Backend& b : hard_backends(true)) {
    const Image ref = render_with(d, j, b, 1);
    int differing = 0;
    for (auto [threads, reverse] : {std::pair{2, false}, {2, true}, {1, true}, {2, false}})
      if (!same_bits(ref, render_with(d, j, b, threads, reverse))) ++differing;
    INFO(b.label() << ": " << differing << " of 4 re-renders differ from the first");
    REQUIRE(differing == 0);
  }
}

// Zero-area triangles (a repeated vertex, three collinear vertices, one
// whose area underflows to 0 in float, one point) are dropped and counted,
// and the image is bit for bit that of the mesh without them.
TEST_CASE("hard.degenerate: zero-area triangles are dropped, counted, and change nothing",
          "[hard][input]") {
  TempDir d("degenerate");
  write_quad_obj(d / "floor.obj", 3.0);
  write_box_obj(d / "clean.obj", {-0.5, 0, -0.5}, {0.5, 1, 0.5});
  // The box (vertices 1..8; 1 = (-0.5,0,-0.5), 2 = (0.5,0,-0.5)), then
  // vertices 9..12 inside its bounds, so the light-mesh grid is the same.
  std::string text = read_text(d / "clean.obj");
  text += "v 0 0 -0.5\nv 1e-20 0 0\nv 0 1e-20 0\nv 0 0 0\n";
  text += "f 1 1 2\n";     // a repeated vertex
  text += "f 1 9 2\n";     // collinear: 9 is the midpoint of 1 and 2
  text += "f 10 11 12\n";  // |n|^2 = 1e-80: 0 in float
  text += "f 12 12 12\n";  // one point
  write_text(d / "dirty.obj", text);
  const Json clean = base_scene({{{"mesh", "floor.obj"}}, {{"mesh", "clean.obj"}}}, 40);
  Json dirty = clean;
  dirty["objects"][1]["mesh"] = "dirty.obj";
  write_text(d / "scene.json", dirty.dump());
  const Scene s = load_scene(d / "scene.json");
  REQUIRE(s.dropped_degenerate == 4);
  REQUIRE(s.triangle_count() == 2 + 12);
  for (const Backend& b : hard_backends(true)) {
    INFO(b.label());
    const Image a = render_with(d, clean, b);
    const Image c = render_with(d, dirty, b);  // leaves the dirty scene in scene.json
    REQUIRE(same_bits(a, c));
  }
  // The CLI says how many it dropped.
  std::string err;
  REQUIRE(
      run_lmm("render " + (d / "scene.json").string() + " --method rt -o " + (d / "o.png").string(),
              &err) == 0);
  REQUIRE_THAT(err, Contains("dropped 4 zero-area triangles"));
}

// A NaN or infinite vertex is an error naming the file and the line (OBJ) or
// the byte (binary PLY), and so is a vertex the transform takes beyond float;
// the CLI exits 1 and writes nothing.
TEST_CASE("hard.nonfinite: NaN and infinite vertices are rejected with a message",
          "[hard][input][errors]") {
  TempDir d("nonfinite");
  const Json j = base_scene({{{"mesh", "m.obj"}}}, 8);
  write_text(d / "scene.json", j.dump());
  const std::string cmd =
      "render -q " + (d / "scene.json").string() + " -o " + (d / "o.png").string();
  std::string err;
  for (const char* coord : {"nan", "inf", "-inf", "1e999"}) {
    write_text(d / "m.obj", fmt::format("v 0 0 0\nv 1 0 0\nv 0 {} 1\nf 1 2 3\n", coord));
    INFO(coord);
    REQUIRE(run_lmm(cmd, &err) == 1);
    REQUIRE_THAT(err, Contains("m.obj:3: vertex 3: non-finite coordinate") &&
                          Contains("fix or remove this vertex") && Contains("/objects/0/mesh"));
    REQUIRE_FALSE(fs::exists(d / "o.png"));
  }
  // Binary PLY: the byte offset of the vertex record.
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float "
      "y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const size_t header = ply.size();
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, std::numeric_limits<float>::infinity(), 1};
  ply.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  const unsigned char n = 3;
  const int32_t idx[3] = {0, 1, 2};
  ply.append(reinterpret_cast<const char*>(&n), 1);
  ply.append(reinterpret_cast<const char*>(idx), sizeof idx);
  write_text(d / "m.ply", ply);
  Json jp = j;
  jp["objects"][0]["mesh"] = "m.ply";
  write_text(d / "scene.json", jp.dump());
  REQUIRE(run_lmm(cmd, &err) == 1);
  REQUIRE_THAT(err, Contains(fmt::format("vertex 2 (byte {}): non-finite", header + 24)));
  // Finite in the file, beyond float after the transform.
  write_text(d / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1e30 1\nf 1 2 3\n");
  Json jt = j;
  jt["objects"][0]["transform"] = {{{"scale", 1e10}}};
  write_text(d / "scene.json", jt.dump());
  REQUIRE(run_lmm(cmd, &err) == 1);
  REQUIRE_THAT(err, Contains("/objects/0/transform") &&
                        Contains("beyond the largest coordinate lmm traces"));
}

// Occluders that are not closed solids: a box without its top, a fin of three
// quads sharing one edge (non-manifold), two triangles of opposite winding
// sharing an edge, and two triangles touching at one vertex. Every module's
// node visibility equals the host's shadow rays (Embree transmittance) at a
// lattice of points generic to the scene's planes: exactly, 0 mismatches.
TEST_CASE("hard.open_meshes: open and non-manifold occluders, every module agrees with rays",
          "[hard][modules]") {
  TempDir d("open");
  write_quad_obj(d / "floor.obj", 3.0);
  // Open box: 5 faces of [-1,-0.2] x [0,0.8] x [-0.5,0.5], no top.
  write_obj(d / "openbox.obj",
            {{-1, 0, -0.5},
             {-0.2, 0, -0.5},
             {-0.2, 0, 0.5},
             {-1, 0, 0.5},
             {-1, 0.8, -0.5},
             {-0.2, 0.8, -0.5},
             {-0.2, 0.8, 0.5},
             {-1, 0.8, 0.5}},
            {{0, 1, 2},
             {0, 2, 3},
             {0, 4, 5},
             {0, 5, 1},
             {1, 5, 6},
             {1, 6, 2},
             {2, 6, 7},
             {2, 7, 3},
             {3, 7, 4},
             {3, 4, 0}});
  // Fin: three quads on the edge x = 0.8, z = 0, y in [0.3, 1.3].
  write_obj(d / "fin.obj",
            {{0.8, 0.3, 0},
             {0.8, 1.3, 0},
             {1.5, 0.3, 0},
             {1.5, 1.3, 0},
             {0.3, 0.3, 0.5},
             {0.3, 1.3, 0.5},
             {0.4, 0.3, -0.6},
             {0.4, 1.3, -0.6}},
            {{0, 2, 3}, {0, 3, 1}, {0, 1, 5}, {0, 5, 4}, {0, 6, 7}, {0, 7, 1}});
  // Mixed winding across an edge, and a bow-tie at one vertex.
  write_obj(d / "odd.obj",
            {{0.2, 1.6, 0.8},
             {1.0, 1.6, 0.8},
             {0.6, 1.6, 1.5},
             {0.6, 1.9, 0.1},
             {-0.5, 1.4, 1.2},
             {-0.2, 1.8, 1.6},
             {-0.9, 1.2, 1.7}},
            {{0, 1, 2}, {0, 3, 1}, {0, 4, 5}, {0, 6, 4}});
  const Json j = base_scene({{{"mesh", "floor.obj"}},
                             {{"mesh", "openbox.obj"}},
                             {{"mesh", "fin.obj"}},
                             {{"mesh", "odd.obj"}}},
                            8);
  write_text(d / "scene.json", j.dump());
  const Scene scene = load_scene(d / "scene.json");
  const std::vector<KernelObject> objs = kernel_objects(scene);
  const EmbreeKernel kernel(objs, 2);
  // The points are the nodes of a 12 x 8 x 12 lattice (GPU modules render node
  // layers and need the grid), its step and origin generic to the planes.
  LightMeshGrid grid;
  grid.origin = {-1.93, 0.071, -1.87};
  grid.h = 0.283;
  grid.dims = {12, 8, 12};
  std::vector<glm::vec3> pts;
  for (int k = 0; k < 12; ++k)
    for (int jj = 0; jj < 8; ++jj)
      for (int i = 0; i < 12; ++i) pts.push_back(glm::vec3(grid.position({i, jj, k})));
  ModuleRegistry reg({LMM_MODULE_DIR});
  int modules = 0;
  for (const Backend& b : hard_backends(true)) {
    if (b.method != "lmm") continue;
    ++modules;
    VisibilityModule m(reg.select(b.module, "test"), "");
    m.set_scene(scene, 1e-5f, &grid);
    size_t mismatch = 0, shadowed = 0;
    for (uint32_t l = 0; l < scene.lights.size(); ++l) {
      std::vector<float> got(pts.size());
      m.query(l, pts.data(), pts.size(), got.data());
      for (size_t i = 0; i < pts.size(); ++i) {
        const float ray = kernel.transmittance(pts[i], scene.lights[l].position);
        if (got[i] != ray) ++mismatch;
        if (ray == 0.0f) ++shadowed;
      }
    }
    INFO(b.label() << ": " << mismatch << " of " << 2 * pts.size() << " points disagree with rays, "
                   << shadowed << " shadowed");
    REQUIRE(shadowed > 100);  // the occluders do occlude
    REQUIRE(mismatch == 0);
  }
  REQUIRE(modules >= 1);
}

// glTF 2.0 and the other model files read through Assimp (issue 20), and the
// OBJ/PLY/OFF files of the same corpus read by our own readers. The corpus is
// Debian's assimp-testmodels (/usr/share/assimp/models), which
// tools/install-deps.sh installs: a missing corpus fails these tests, it does
// not skip them. Hand-made fixtures: tests/data/gltf (make_fixtures.py).
#include <fmt/format.h>
#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/mesh_assimp.h"
#include "core/metrics.h"
#include "core/scene.h"
#include "core/scene_from_model.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using Json = nlohmann::json;

namespace {

const fs::path kCorpus = "/usr/share/assimp/models";

// A corpus file; fails (not skips) when the package is missing.
fs::path corpus(const std::string& rel) {
  const fs::path p = kCorpus / rel;
  INFO(
      "assimp-testmodels is missing: run tools/install-deps.sh (Debian package "
      "assimp-testmodels)");
  REQUIRE(fs::is_regular_file(p));
  return p;
}

fs::path fixture(const std::string& name) {
  return fs::path(LMM_SOURCE_DIR) / "tests/data/gltf" / name;
}

std::string model_error(const fs::path& file) {
  try {
    load_model_scene(file);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

bool has_warning(const Scene& s, const std::string& part) {
  for (const std::string& w : s.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

size_t count_warnings(const Scene& s, const std::string& part) {
  size_t n = 0;
  for (const std::string& w : s.warnings) n += w.find(part) != std::string::npos;
  return n;
}

}  // namespace

TEST_CASE("gltf: 2CylinderEngine.glb gives all 121,496 triangles and uses its camera", "[gltf]") {
  const fs::path engine = corpus("glTF2/2CylinderEngine-glTF-Binary/2CylinderEngine.glb");
  const Model m = load_model(engine);
  // Counted from the file's JSON: 67 of its 82 nodes place one of its 29
  // meshes, 115 primitives in all (Assimp makes one mesh of each of the 34
  // primitives); flattened, every placed primitive counts.
  CHECK(m.mesh.triangles.size() == 121496);
  CHECK(m.instances == 115);
  CHECK(m.meshes == 34);
  const Scene s = load_model_scene(engine);
  // Zero-area triangles are dropped and counted (lmm render reports them).
  CHECK(s.triangle_count() + s.dropped_degenerate == 121496);
  CHECK(s.dropped_degenerate == 11160);
  // Node 81's matrix: eye = its translation, looking down its -z; yfov
  // 0.3143463730812073 rad (all from the file, tolerance float rounding).
  CHECK_FALSE(has_warning(s, "no camera"));
  CHECK(s.camera.eye.x == Approx(1005.9874267578125).epsilon(1e-6));
  CHECK(s.camera.eye.y == Approx(766.3170776367188).epsilon(1e-6));
  CHECK(s.camera.eye.z == Approx(953.3455810546875).epsilon(1e-6));
  const glm::dvec3 f = glm::normalize(s.camera.look_at - s.camera.eye);
  CHECK(glm::length(f + glm::dvec3(0.6246951818466187, 0.4685211479663849, 0.6246950030326843)) <
        1e-6);
  CHECK(s.camera.fov_y_deg == Approx(0.3143463730812073 * 180 / M_PI).epsilon(1e-6));
  CHECK(s.camera.width == 640);
  CHECK(s.camera.height == 640);  // aspectRatio 1

  TempDir d("engine");
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --size 48x48 --method rt", engine.string(),
                              (d / "e.png").string()),
                  &err) == 0);
  CHECK_THAT(err, Contains("dropped 11160 zero-area triangles"));
  CHECK(fs::exists(d / "e.png"));
}

TEST_CASE("gltf: BoxTextured as .gltf, .glb and embedded .gltf gives the same image", "[gltf]") {
  TempDir d("boxes");
  const std::vector<fs::path> files = {corpus("glTF2/BoxTextured-glTF/BoxTextured.gltf"),
                                       corpus("glTF2/BoxTextured-glTF-Binary/BoxTextured.glb"),
                                       corpus("glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf")};
  std::vector<Image> images;
  for (size_t i = 0; i < files.size(); ++i) {
    const fs::path out = d / fmt::format("b{}.pfm", i);
    std::string err;
    INFO(files[i]);
    REQUIRE(run_lmm(fmt::format("render {} -o {} --size 32x32 -q", files[i].string(), out.string()),
                    &err) == 0);
    // Textures are ignored, said once.
    CHECK(err.find("textures are ignored") != std::string::npos);
    CHECK(err.find("textures are ignored") == err.rfind("textures are ignored"));
    images.push_back(read_image(out));
  }
  // Not a blank picture: the box covers well over 100 of the 1,024 pixels.
  int box = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) box += glm::length(images[0].at(x, y) - glm::vec3(0.05f)) > 0.05f;
  CHECK(box > 100);
  // The same bits (tolerance 0): one importer, the same data.
  CHECK(compare_images(images[0], images[1]).max_abs == 0.0);
  CHECK(compare_images(images[0], images[2]).max_abs == 0.0);
}

TEST_CASE("gltf: malformed files give one clear error naming the file and no output", "[gltf]") {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"glTF2/MissingBin/BoxTextured.gltf",
       "BoxTextured0.bin: cannot open file the model refers to"},
      {"glTF2/RecursiveNodes/RecursiveNodes.gltf", "recursive reference"},
      {"glTF2/SchemaFailures/sceneWrongType.gltf", "\"scene\" was not of type \"uint\""},
      {"glTF2/TestNoRootNode/NoScene.gltf", "No scene"},
      {"glTF2/TestNoRootNode/SceneWithoutNodes.gltf", "no triangles to render"},
      {"glTF2/wrongTypes/badArray.gltf", "not of type \"array\""},
      {"glTF2/wrongTypes/badExtension.gltf", "not of type \"object\""},
      {"glTF2/wrongTypes/badNumber.gltf", "not of type \"number\""},
      {"glTF2/wrongTypes/badObject.gltf", "not of type \"object\""},
      {"glTF2/wrongTypes/badString.gltf", "not of type \"string\""},
      {"glTF2/wrongTypes/badUint.gltf", "not of type \"uint\""},
      {"glTF2/IndexOutOfRange/IndexOutOfRange.gltf", "out-of-range indices"},
      {"glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf", "has no faces"},
      // Infinite coordinates: refused here, never handed to Embree.
      {"glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "non-finite x (-inf)"},
  };
  TempDir d("malformed");
  for (const auto& [rel, what] : cases) {
    const fs::path file = corpus(rel);
    INFO(rel);
    std::string err;
    CHECK(run_lmm(fmt::format("render {} -o {}", file.string(), (d / "o.png").string()), &err) ==
          1);
    CHECK_THAT(err, StartsWith("lmm: error: " + file.string() + ": ") && Contains(what));
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);  // one line, one error
    CHECK_FALSE(fs::exists(d / "o.png"));
  }
}

TEST_CASE("gltf: a file with only points or lines is refused", "[gltf]") {
  CHECK_THAT(model_error(fixture("points.gltf")),
             StartsWith(fixture("points.gltf").string() + ": the file has no triangles") &&
                 Contains("4 points or line segments"));
}

TEST_CASE("gltf: camera, KHR_lights_punctual and KHR_materials_* follow the documented rules",
          "[gltf]") {
  const Scene s = load_model_scene(fixture("lights.gltf"));
  // Node "cam": translation (0, 3, 6), turned 30 degrees down about x; yfov
  // 0.8 rad, aspectRatio 1.5 (640 x 427). Tolerances: float data.
  CHECK(glm::length(s.camera.eye - glm::dvec3(0, 3, 6)) < 1e-6);
  const glm::dvec3 f = glm::normalize(s.camera.look_at - s.camera.eye);
  CHECK(glm::length(f - glm::dvec3(0, -0.5, -std::sqrt(0.75))) < 1e-6);
  CHECK(s.camera.fov_y_deg == Approx(0.8 * 180 / M_PI).epsilon(1e-6));
  CHECK(s.camera.height == 427);
  // Lights: colour × intensity, the brightest scaled to 1 (point 20, spot 10,
  // directional 5); the directional light 100 model radii up (it points down).
  REQUIRE(s.lights.size() == 3);
  CHECK(glm::length(s.lights[0].position - glm::vec3(0, 5, 0)) < 1e-5f);
  CHECK(glm::length(s.lights[0].intensity - glm::vec3(1, 0.5f, 0.25f)) < 1e-6f);
  CHECK(glm::length(s.lights[1].position - glm::vec3(3, 5, 0)) < 1e-5f);
  CHECK(glm::length(s.lights[1].intensity - glm::vec3(0.5f)) < 1e-6f);
  CHECK(glm::length(s.lights[2].intensity - glm::vec3(0.25f)) < 1e-6f);
  // The model's box: x, z in [-2, 2], y in [0, 1.5]; radius = half its diagonal.
  const double radius = 0.5 * std::sqrt(4.0 * 4.0 * 2 + 1.5 * 1.5);
  CHECK(s.lights[2].position.y == Approx(0.75 + 100 * radius).epsilon(1e-5));
  CHECK(std::fabs(s.lights[2].position.x) < 1e-3f);
  CHECK(count_warnings(s, "spot lights are rendered as point lights") == 1);
  CHECK(count_warnings(s, "directional lights are rendered as point lights") == 1);
  // Materials: floor kd = baseColor; glass kt = transmission 0.75, ior 1.33,
  // kd = baseColor × (1 - 0.75), no mirror (metallic 0).
  REQUIRE(s.objects.size() == 2);
  const Material& floor = s.material_of(0);
  const Material& glass = s.material_of(1);
  CHECK(glm::length(floor.kd - glm::vec3(0.2f, 0.4f, 0.6f)) < 1e-6f);
  CHECK(floor.kt == 0.0f);
  CHECK(glass.kt == Approx(0.75).epsilon(1e-6));
  CHECK(glass.ior == Approx(1.33).epsilon(1e-6));
  CHECK(glm::length(glass.kd - glm::vec3(0.25f)) < 1e-6f);
  CHECK(glass.ks == glm::vec3(0.0f));
}

TEST_CASE("gltf: the mirror rule: ks only for metallic >= 0.9 and roughness <= 0.1", "[gltf]") {
  const Model m = load_model(fixture("materials.gltf"));
  REQUIRE(m.materials.size() >= 5);
  // mirror: metallic 1, roughness 0.05: ks = baseColor, kd = baseColor × 0.
  CHECK(glm::length(m.materials[0].ks - glm::vec3(0.9f, 0.8f, 0.7f)) < 1e-6f);
  CHECK(m.materials[0].kd == glm::vec3(0.0f));
  // edge: metallic 0.9, roughness 0.1 (both bounds included): ks = 0.5, kd = 0.05.
  CHECK(glm::length(m.materials[1].ks - glm::vec3(0.5f)) < 1e-6f);
  CHECK(glm::length(m.materials[1].kd - glm::vec3(0.05f)) < 1e-6f);
  // rough_metal (roughness 0.2) and plastic (metallic 0.5): diffuse only.
  CHECK(m.materials[2].ks == glm::vec3(0.0f));
  CHECK(glm::length(m.materials[2].kd - glm::vec3(0.9f, 0.8f, 0.7f)) < 1e-6f);
  CHECK(m.materials[3].ks == glm::vec3(0.0f));
  CHECK(glm::length(m.materials[3].kd - glm::vec3(0.1f, 0.6f, 0.2f)) < 1e-6f);
  // textured: its image file does not exist, which does not matter; said once.
  CHECK(std::count(m.mesh.notes.begin(), m.mesh.notes.end(),
                   "textures are ignored: materials use their colour factors "
                   "(docs/scenes-gltf.md)") == 1);
}

TEST_CASE("gltf: a scene object may name a .gltf as its mesh, transforms after the nodes'",
          "[gltf]") {
  TempDir d("gltfmesh");
  Json j = minimal_scene();
  write_quad_obj(d / "quad.obj", 1.0);
  // The card (material 1) sits at y = 1.5 by its node; the object lifts it by 1.
  j["objects"][0] = {{"mesh", fixture("lights.gltf").string()},
                     {"mesh_material", 1},
                     {"transform", {{{"translate", {0, 1, 0}}}}}};
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  REQUIRE(s.objects.size() == 1);
  CHECK(s.objects[0].triangles.size() == 2);
  REQUIRE(s.objects[0].positions.size() == 4);
  for (const glm::vec3& p : s.objects[0].positions) CHECK(p.y == Approx(2.5).margin(1e-6));

  // Without mesh_material: every triangle of the file (ground 2 + card 2).
  j["objects"][0].erase("mesh_material");
  write_text(d / "scene.json", j.dump());
  CHECK(load_scene(d / "scene.json").triangle_count() == 4);

  // mesh_material out of range, or on a mesh file without materials.
  j["objects"][0]["mesh_material"] = 7;
  write_text(d / "scene.json", j.dump());
  std::string err;
  try {
    load_scene(d / "scene.json");
  } catch (const InputError& e) {
    err = e.what();
  }
  CHECK_THAT(err, Contains("/objects/0/mesh_material") && Contains("has 3 materials"));
  j["objects"][0] = {{"mesh", "quad.obj"}, {"mesh_material", 0}};
  write_text(d / "scene.json", j.dump());
  err.clear();
  try {
    load_scene(d / "scene.json");
  } catch (const InputError& e) {
    err = e.what();
  }
  CHECK_THAT(err, Contains("/objects/0/mesh_material") &&
                      Contains("applies to model files (.gltf, .glb, ...) only"));
}

TEST_CASE("gltf: --print-scene writes the scene that lmm render renders", "[gltf]") {
  TempDir d("printscene");
  std::string err;
  const fs::path model = fixture("lights.gltf");
  REQUIRE(run_lmm(fmt::format("render {} --print-scene {}", model.string(),
                              (d / "scene.json").string()),
                  &err) == 0);
  const Json doc = Json::parse(read_text(d / "scene.json"));
  CHECK(doc["format"] == "whitted-scene-1");
  CHECK(doc["objects"].size() == 2);
  REQUIRE(run_lmm(fmt::format("render {} -o {} --size 24x16 -q", model.string(),
                              (d / "model.pfm").string())) == 0);
  REQUIRE(run_lmm(fmt::format("render {} -o {} --size 24x16 -q", (d / "scene.json").string(),
                              (d / "scene.pfm").string())) == 0);
  // The same bits (tolerance 0).
  CHECK(compare_images(read_image(d / "model.pfm"), read_image(d / "scene.pfm")).max_abs == 0.0);
  // The scene settings given with --print-scene are written into the scene:
  // it renders as the model does with them (tolerance 0).
  const std::string settings =
      "--size 20x14 --method lmm --h 0.4 --r-over-h 3.1 --origin 0.1,0.2,0.3 --secondary false "
      "--penumbra light --light-radius 0.25 --aa 2 --aa-threshold 0.2";
  REQUIRE(run_lmm(fmt::format("render {} --print-scene {} {} -q", model.string(),
                              (d / "set.json").string(), settings)) == 0);
  const Json set = Json::parse(read_text(d / "set.json"));
  CHECK(set["camera"]["width"] == 20);
  CHECK(set["render"]["lightmesh"]["h"] == 0.4);
  CHECK(set["render"]["lightmesh"]["penumbra"] == "light");
  CHECK(set["lights"][0]["radius"] == 0.25);
  REQUIRE(run_lmm(fmt::format("render {} -o {} {} -q", model.string(),
                              (d / "model_set.pfm").string(), settings)) == 0);
  REQUIRE(run_lmm(fmt::format("render {} -o {} -q", (d / "set.json").string(),
                              (d / "scene_set.pfm").string())) == 0);
  CHECK(compare_images(read_image(d / "model_set.pfm"), read_image(d / "scene_set.pfm")).max_abs ==
        0.0);
  // What a scene file has no key for is refused, and nothing is written.
  CHECK(run_lmm(fmt::format("render {} --print-scene {} --method area --light-samples 4",
                            model.string(), (d / "x.json").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("--method area, --light-samples have no key in a scene file"));
  CHECK_FALSE(fs::exists(d / "x.json"));
  // -o and --print-scene together, or --print-scene of a scene: an error.
  CHECK(run_lmm(fmt::format("render {} -o {} --print-scene {}", model.string(),
                            (d / "x.png").string(), (d / "x.json").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("give one"));
  CHECK(run_lmm(fmt::format("render {} --print-scene {}", (d / "scene.json").string(),
                            (d / "x.json").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("is not a model file"));
  CHECK_FALSE(fs::exists(d / "x.json"));
}

TEST_CASE("gltf: hostile files: a device as buffer, shared and deep nodes, deep JSON", "[gltf]") {
  TempDir d("gltfhostile");
  // A buffer naming /dev/zero is refused before a byte of it is read.
  fs::create_symlink("/dev/zero", d / "zero.bin");
  std::string text = read_text(fixture("points.gltf"));
  const size_t at = text.find("data:application");
  REQUIRE(at != std::string::npos);
  text.replace(at, text.find('"', at) - at, "zero.bin");
  write_text(d / "zero.gltf", text);
  CHECK_THAT(model_error(d / "zero.gltf"),
             StartsWith((d / "zero.gltf").string() + ": ") && Contains("not a regular file"));
  // A node with two parents: Assimp would copy it once per path (2^20 nodes
  // for a chain of 20 such pairs); glTF forbids it.
  Json dag = Json::parse(read_text(fixture("points.gltf")));
  // Node 2i has children 2i+1 and 2i+2, node 2i+1 has child 2i+2: 20 diamonds.
  dag["nodes"] = Json::array();
  for (int i = 0; i < 20; ++i) {
    dag["nodes"].push_back({{"children", {2 * i + 1, 2 * i + 2}}});
    dag["nodes"].push_back({{"children", {2 * i + 2}}});
  }
  dag["nodes"].push_back({{"mesh", 0}});
  dag["scenes"][0]["nodes"] = {0};
  write_text(d / "dag.gltf", dag.dump());
  CHECK_THAT(model_error(d / "dag.gltf"),
             StartsWith((d / "dag.gltf").string() + ": nodes[2] is a child of both nodes[0] and "
                                                    "nodes[1]"));
  // A chain of 100,000 nodes: Assimp's recursion overflowed the stack.
  Json chain = Json::parse(read_text(fixture("points.gltf")));
  chain["nodes"] = Json::array();
  for (int i = 0; i < 100000; ++i) chain["nodes"].push_back({{"children", {i + 1}}});
  chain["nodes"].push_back({{"mesh", 0}});
  chain["scenes"][0]["nodes"] = {0};
  write_text(d / "chain.gltf", chain.dump());
  CHECK_THAT(model_error(d / "chain.gltf"),
             StartsWith((d / "chain.gltf").string() + ": nodes[1001] is nested 1001 levels deep"));
  // 100,000 nested arrays: refused by the depth bound, not by a stack overflow.
  write_text(d / "deep.gltf", "{\"asset\": " + std::string(100000, '[') + "}");
  CHECK_THAT(model_error(d / "deep.gltf"),
             StartsWith((d / "deep.gltf").string() + ": ") && Contains("nested more than 64 deep"));
}

TEST_CASE("mesh corpus: Assimp's OBJ, PLY and OFF test files with our readers", "[gltf][mesh_io]") {
  // Each file: the triangles it gives, or a part of its error. Points, lines
  // and files that are wrong are refused; the rest are read.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"OBJ/WusonOBJ.obj", ""},
      {"OBJ/box.obj", ""},
      {"OBJ/box_UTF16BE.obj", "NUL byte in the file"},
      {"OBJ/box_longline.obj", "944"},  // 5 quads and one face of 936 vertices
      {"OBJ/box_mat_with_spaces.obj", ""},
      {"OBJ/box_without_lineending.obj", ""},
      {"OBJ/concave_polygon.obj", ""},
      {"OBJ/cube_mtllib_after_g.obj", ""},
      {"OBJ/cube_usemtl.obj", ""},
      {"OBJ/cube_with_vertexcolors.obj", ""},
      {"OBJ/cube_with_vertexcolors_uni.obj", ""},
      {"OBJ/empty_mat.obj", ""},
      {"OBJ/multiple_spaces.obj", ""},
      {"OBJ/number_formats.obj", "'3.1+e2' is not a number"},
      {"OBJ/point_cloud.obj", "the mesh has no faces"},
      {"OBJ/regr01.obj", ""},
      {"OBJ/regr_3429812.obj", ""},
      {"OBJ/space_in_material_name.obj", ""},
      {"OBJ/spider.obj", ""},
      {"OBJ/testline.obj", "the mesh has no faces"},
      {"OBJ/testmixed.obj", ""},
      {"OBJ/testpoints.obj", "the mesh has no faces"},
      {"PLY/Wuson.ply", "3732"},  // a free-text line in the header, read as a comment
      {"PLY/cube.ply", ""},
      {"PLY/cube_binary.ply", ""},
      {"PLY/cube_uv.ply", ""},
      {"PLY/float-color.ply", ""},
      {"PLY/issue623.ply", "declared as a property of element 'vertex'"},
      {"PLY/points.ply", "the mesh has no faces"},
      {"PLY/pond.0.ply", "truncated binary data"},
      {"OFF/Cube.off", ""},
      {"OFF/Wuson.off", ""},
      {"OFF/invalid.off", "face 0 has 0 vertices"},
  };
  int read = 0;
  for (const auto& [rel, expect] : cases) {
    const fs::path file = corpus(rel);
    INFO(rel);
    std::string err;
    size_t triangles = 0;
    std::vector<std::string> notes;
    try {
      MeshData m = load_mesh(file);
      triangles = m.triangles.size();
      notes = m.notes;
    } catch (const InputError& e) {
      err = e.what();
    }
    const bool number = !expect.empty() && std::isdigit(static_cast<unsigned char>(expect[0]));
    if (expect.empty() || number) {
      CHECK(err == "");
      CHECK(triangles > 0);
      if (number) CHECK(std::to_string(triangles) == expect);
      read += err.empty();
    } else {
      CHECK_THAT(err, StartsWith(file.string()) && Contains(expect));
    }
    if (rel == "PLY/Wuson.ply") {
      REQUIRE(notes.size() == 1);
      CHECK_THAT(notes[0], Contains("header line 3 starts with 'Created'"));
    }
  }
  CHECK(read == 24);  // 22 before issue 20, then box_longline.obj and Wuson.ply
}

TEST_CASE("mesh_io: an OBJ face of more than 255 vertices gives its own fan", "[mesh_io]") {
  TempDir d("longface");
  // A convex 600-gon: its fan (0,k,k+1) has 598 triangles.
  std::string obj;
  const int n = 600;
  for (int i = 0; i < n; ++i)
    obj += fmt::format("v {} 0 {}\n", std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n));
  obj += "f";
  for (int i = 1; i <= n; ++i) obj += fmt::format(" {}", i);
  obj += "\nf 1 2 3\n";  // a short face after it keeps its place
  write_text(d / "long.obj", obj);
  const MeshData m = load_mesh(d / "long.obj");
  REQUIRE(m.triangles.size() == size_t(n - 2 + 1));
  for (int k = 1; k + 1 < n; ++k)
    CHECK(m.triangles[size_t(k - 1)] == glm::u32vec3(0, uint32_t(k), uint32_t(k + 1)));
  CHECK(m.triangles.back() == glm::u32vec3(0, 1, 2));
}

TEST_CASE("gltf: a model whose material names hold dots loads", "[gltf]") {
  // Blender names materials "Grey.003": the scene's dotted-key expansion
  // used to split them and refuse the file.
  const fs::path file = corpus("BLEND/4Cubes4Mats_248.blend");
  nlohmann::ordered_json doc;
  const Scene s = load_model_scene(file, &doc, file.parent_path());
  int dotted = 0;
  for (const auto& [name, material] : doc["materials"].items())
    dotted += name.find('.') != std::string::npos;
  REQUIRE(s.objects.size() >= 4);
  REQUIRE(s.materials.size() >= 4);
  REQUIRE(dotted >= 1);
}

TEST_CASE("gltf: a perspective camera's yfov <= 0 is an error; an orthographic one a note",
          "[gltf]") {
  // yfov 0 and -1 were reported as an orthographic camera and replaced by
  // the default one, while yfov 4 (rad) was an error.
  TempDir d("gltfcam");
  const nlohmann::json base = nlohmann::json::parse(read_text(fixture("lights.gltf")));
  for (double yfov : {0.0, -1.0}) {
    INFO(yfov);
    nlohmann::json j = base;
    j["cameras"][0]["perspective"]["yfov"] = yfov;
    write_text(d / "cam.gltf", j.dump());
    REQUIRE_THAT(model_error(d / "cam.gltf"),
                 Contains("cam.gltf") && Contains("yfov is") && Contains("it must be in (0, 180)"));
  }
  nlohmann::json ortho = base;
  ortho["cameras"][0] = {
      {"type", "orthographic"},
      {"orthographic", {{"xmag", 2}, {"ymag", 2}, {"znear", 0.1}, {"zfar", 100}}}};
  write_text(d / "ortho.gltf", ortho.dump());
  REQUIRE(has_warning(load_model_scene(d / "ortho.gltf"), "is orthographic"));
  ortho["cameras"][0]["orthographic"]["xmag"] = -2;  // glTF: non-zero, may be negative
  write_text(d / "ortho.gltf", ortho.dump());
  REQUIRE(has_warning(load_model_scene(d / "ortho.gltf"), "is orthographic"));
}

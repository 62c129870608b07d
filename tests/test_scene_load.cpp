// Scene loading: defaults, transforms, smooth normals, and every kind of bad
// input giving an error that names the file and the JSON path or line.
#include <catch2/catch.hpp>
#include <glm/geometric.hpp>

#include "core/error.h"
#include "core/scene.h"
#include "core/transform.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;
using Catch::Matchers::Contains;

namespace {

Json minimal() {
  return minimal_scene();
}

struct Fixture {
  TempDir dir{"scene"};
  Fixture() { write_quad_obj(dir / "quad.obj", 1.0); }
  fs::path write(const Json& j) {
    write_text(dir / "scene.json", j.dump(2));
    return dir / "scene.json";
  }
  // Loads and returns the error message (fails the test if no error).
  std::string error_of(const Json& j) { return error_of_file(write(j)); }
  static std::string error_of_file(const fs::path& f) {
    try {
      load_scene(f);
    } catch (const InputError& e) {
      return e.what();
    }
    FAIL("expected an InputError");
    return "";
  }
};

}  // namespace

TEST_CASE("scene: defaults of the format", "[scene]") {
  Fixture fx;
  Scene s = load_scene(fx.write(minimal()));
  REQUIRE(s.max_depth == 5);
  REQUIRE(s.background == glm::vec3(0.0f));
  REQUIRE(s.ambient == glm::vec3(0.0f));
  REQUIRE(s.encoding == Encoding::Linear);
  REQUIRE(s.camera.up == glm::dvec3(0, 1, 0));
  REQUIRE(s.lights[0].radius == 0.0f);
  REQUIRE(s.lights[0].intensity == glm::vec3(1.0f));
  const Material& m = s.materials[s.objects[0].material];
  REQUIRE(m.kd == glm::vec3(0.8f));
  REQUIRE(m.ka == 1.0f);
  REQUIRE(m.ks == glm::vec3(0.0f));
  REQUIRE(m.kt == 0.0f);
  REQUIRE(m.ior == 1.0f);
  REQUIRE(s.render.method == "lmm");
  REQUIRE(s.render.lightmesh.r_over_h == Approx(2.1));
  REQUIRE(s.render.lightmesh.secondary);
  REQUIRE(s.render.visibility == "embree");
  REQUIRE(s.render.camera_depth == "embree");
  REQUIRE(s.triangle_count() == 2);
}

TEST_CASE("scene: nested and dotted keys mean the same", "[scene]") {
  Fixture fx;
  Json a = minimal(), b = minimal();
  a["output"] = {{"encoding", "srgb"}};
  a["render"] = {{"lightmesh", {{"h", 0.5}, {"r_over_h", 3.1}}}};
  b["output.encoding"] = "srgb";
  b["render"] = {{"lightmesh.h", 0.5}, {"lightmesh.r_over_h", 3.1}};
  Scene sa = load_scene(fx.write(a));
  Scene sb = load_scene(fx.write(b));
  REQUIRE(sa.encoding == Encoding::Srgb);
  REQUIRE(sb.encoding == Encoding::Srgb);
  REQUIRE(*sa.render.lightmesh.h == 0.5);
  REQUIRE(*sb.render.lightmesh.h == 0.5);
  REQUIRE(sb.render.lightmesh.r_over_h == 3.1);
  Json c = minimal();
  c["output"] = {{"encoding", "srgb"}};
  c["output.encoding"] = "linear";
  REQUIRE_THAT(fx.error_of(c), Contains("given twice"));
}

TEST_CASE("scene: material names with dots are names, not dotted keys", "[scene]") {
  // Blender's and glTF exporters' usual names ("Material.001") were split
  // into /materials/Material/001 and refused as unknown keys.
  Fixture fx;
  Json j = minimal();
  j["materials"] = {{"Material.001", {{"kd", {0.1, 0.7, 0.2}}}}, {"red.01.b", {{"kd", 0.9}}}};
  j["objects"][0]["material"] = "Material.001";
  const Scene s = load_scene(fx.write(j));
  const Material& m = s.materials[s.objects[0].material];
  REQUIRE(m.kd == glm::vec3(0.1f, 0.7f, 0.2f));
  // A dotted path to a material, and to one of its properties, still works:
  // a key whose value is no object is a name and a property.
  Json k = minimal();
  k["materials.Material.001"] = {{"kd", 0.25}};
  k["objects"][0]["material"] = "Material.001";
  const Scene t = load_scene(fx.write(k));
  REQUIRE(t.materials[t.objects[0].material].kd == glm::vec3(0.25f));
  for (const char* form : {"top", "inside"}) {
    INFO(form);
    Json p = minimal();
    if (std::string(form) == "top")
      p["materials.red.kd"] = 0.5, p["materials.Material.001.ks"] = 0.25;
    else
      p["materials"] = {{"red.kd", 0.5}, {"Material.001.ks", 0.25}};
    p["objects"].push_back(p["objects"][0]);
    p["objects"][0]["material"] = "red";
    p["objects"][1]["material"] = "Material.001";
    const Scene u = load_scene(fx.write(p));
    REQUIRE(u.materials[u.objects[0].material].kd == glm::vec3(0.5f));
    REQUIRE(u.materials[u.objects[1].material].ks == glm::vec3(0.25f));
  }
  // An object naming a material that is not there is still an error.
  j["objects"][0]["material"] = "Material";
  REQUIRE_THAT(fx.error_of(j), Contains("Material"));
}

TEST_CASE("scene: a key given twice in one object is refused with its path", "[scene][errors]") {
  // nlohmann keeps the last of two equal keys: a second "kd" or "max_depth"
  // used to win silently.
  Fixture fx;
  const std::string base = minimal().dump();
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const size_t at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    write_text(fx.dir / "dup.json", t);
    return Fixture::error_of_file(fx.dir / "dup.json");
  };
  CHECK_THAT(with("\"format\"", "\"max_depth\":5,\"max_depth\":0,\"format\""),
             Contains("dup.json: /max_depth: the key is given twice"));
  CHECK_THAT(with("\"fov_y_deg\"", "\"fov_y_deg\":30,\"fov_y_deg\""),
             Contains("/camera/fov_y_deg: the key is given twice"));
  CHECK_THAT(with("\"intensity\"", "\"intensity\":2,\"intensity\""),
             Contains("/lights/0/intensity: the key is given twice"));
  // The same key in two objects is no duplicate.
  Json two = minimal();
  two["objects"].push_back(two["objects"][0]);
  REQUIRE(load_scene(fx.write(two)).objects.size() == 2);
}

TEST_CASE("scene: an up vector whose length overflows is taken by its direction", "[scene]") {
  // [0, 1e308, 1e308] was refused as "parallel to the view direction": its
  // length squared overflowed.
  Fixture fx;
  Json j = minimal();
  j["camera"]["up"] = {0, 1e308, 1e308};
  const Scene a = load_scene(fx.write(j));
  REQUIRE(glm::length(a.camera.up) == Approx(std::sqrt(2.0)));
  REQUIRE(a.camera.up.y == a.camera.up.z);
  j["camera"]["up"] = {0, 1e-320, 0};
  REQUIRE(load_scene(fx.write(j)).camera.up == glm::dvec3(0, 1, 0));
  j["camera"]["up"] = {0, 3, 0};  // ordinary ones are kept as given
  REQUIRE(load_scene(fx.write(j)).camera.up == glm::dvec3(0, 3, 0));
}

TEST_CASE("scene: transforms apply in order", "[scene]") {
  JsonAt at{nullptr, ""};
  // rotate_deg about y by +90 (counter-clockwise, right-handed): x goes to -z.
  glm::dvec3 r = rotate_xyz_deg({1, 0, 0}, {0, 90, 0});
  REQUIRE(r == glm::dvec3(0, 0, -1));
  r = rotate_xyz_deg({0, 1, 0}, {90, 0, 0});  // about x: y goes to z
  REQUIRE(r == glm::dvec3(0, 0, 1));
  r = rotate_xyz_deg({1, 0, 0}, {0, 0, 90});  // about z: x goes to y
  REQUIRE(r == glm::dvec3(0, 1, 0));
  // x first, then y: (0,1,0) -> (0,0,1) -> (1,0,0)
  r = rotate_xyz_deg({0, 1, 0}, {90, 90, 0});
  REQUIRE(glm::length(r - glm::dvec3(1, 0, 0)) < 1e-15);

  std::string file = "t.json";
  JsonAt t{&file, "/objects/0/transform"};
  Json ops = Json::parse(R"([{"scale": 2}, {"translate": [1, 2, 3]},
                             {"fit": {"height": 4, "base_center": [10, 0, 0]}}])");
  std::vector<glm::dvec3> pos = {{0, 0, 0}, {1, 1, 1}};
  apply_transform(read_transform(ops, t), pos, t);
  // after scale+translate: (1,2,3),(3,4,5); box y 2..4 -> height 4 => s = 2;
  // base centre (2,2,4) goes to (10,0,0).
  REQUIRE(pos[0] == glm::dvec3(8, 0, -2));
  REQUIRE(pos[1] == glm::dvec3(12, 4, 2));

  Json size_fit = Json::parse(R"([{"fit": {"size": 1, "base_center": [0, 0, 0]}}])");
  pos = {{0, 0, 0}, {4, 1, 2}};
  apply_transform(read_transform(size_fit, t), pos, t);
  REQUIRE(pos[0] == glm::dvec3(-0.5, 0, -0.25));
  REQUIRE(pos[1] == glm::dvec3(0.5, 0.25, 0.25));
}

TEST_CASE("scene: smooth normals are the normalized sum of face normals", "[scene]") {
  Fixture fx;
  // Two triangles folded along the x axis at 90 degrees: one faces +y, one +z.
  write_obj(fx.dir / "fold.obj", {{0, 0, 0}, {1, 0, 0}, {0, 0, -2}, {0, 1, 0}},
            {{0, 1, 2}, {0, 1, 3}});
  Json j = minimal();
  j["objects"] = {{{"mesh", "fold.obj"}, {"smooth", true}}};
  Scene s = load_scene(fx.write(j));
  const Object& o = s.objects[0];
  REQUIRE(o.vertex_normals.size() == 4);
  // Face normals (unnormalized): (0,2,0) (area 1) and (0,0,1) (area 0.5):
  // the shared vertices get normalize(0,2,1).
  glm::vec3 e = glm::normalize(glm::vec3(0, 2, 1));
  REQUIRE(glm::length(o.vertex_normals[0] - e) < 1e-6f);
  REQUIRE(glm::length(o.vertex_normals[1] - e) < 1e-6f);
  REQUIRE(glm::length(o.vertex_normals[2] - glm::vec3(0, 1, 0)) < 1e-6f);
  REQUIRE(glm::length(o.vertex_normals[3] - glm::vec3(0, 0, 1)) < 1e-6f);
}

TEST_CASE("scene: zero-area triangles are dropped and counted", "[scene]") {
  Fixture fx;
  write_obj(fx.dir / "deg.obj", {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}, {2, 0, 0}},
            {{0, 2, 1}, {0, 1, 3}, {1, 1, 2}});
  Json j = minimal();
  j["objects"] = {{{"mesh", "deg.obj"}}};
  Scene s = load_scene(fx.write(j));
  REQUIRE(s.triangle_count() == 1);
  REQUIRE(s.dropped_degenerate == 2);
}

TEST_CASE("scene: bad input names the file and the JSON path", "[scene][errors]") {
  Fixture fx;
  const std::string file = (fx.dir / "scene.json").string();

  SECTION("malformed JSON gives line and column") {
    write_text(fx.dir / "scene.json", "{\n  \"format\": \"whitted-scene-1\",\n  \"camera\": {,\n}");
    std::string e = Fixture::error_of_file(fx.dir / "scene.json");
    REQUIRE_THAT(e, Contains(file + ":3:") && Contains("malformed JSON"));
  }
  SECTION("unknown key") {
    Json j = minimal();
    j["camera"]["fovy"] = 40;
    REQUIRE_THAT(fx.error_of(j),
                 Contains(file) && Contains("/camera/fovy") && Contains("unknown key"));
    j = minimal();
    j["objects"][0]["transfrom"] = Json::array();
    REQUIRE_THAT(fx.error_of(j), Contains("/objects/0/transfrom") && Contains("transform"));
  }
  SECTION("wrong types") {
    Json j = minimal();
    j["camera"]["width"] = "800";
    REQUIRE_THAT(fx.error_of(j),
                 Contains("/camera/width") && Contains("expected a number, got a string"));
    j = minimal();
    j["camera"]["width"] = 800.5;
    REQUIRE_THAT(fx.error_of(j), Contains("/camera/width") && Contains("integer"));
    j = minimal();
    j["lights"][0]["position"] = {1, 2};
    REQUIRE_THAT(fx.error_of(j), Contains("/lights/0/position") && Contains("3 numbers"));
    j = minimal();
    j["objects"][0]["smooth"] = 1;
    REQUIRE_THAT(fx.error_of(j), Contains("/objects/0/smooth") && Contains("true or false"));
  }
  SECTION("missing keys and bad values") {
    Json j = minimal();
    j.erase("format");
    REQUIRE_THAT(fx.error_of(j), Contains("missing required key \"format\""));
    j = minimal();
    j["objects"][0]["material"] = "nope";
    REQUIRE_THAT(fx.error_of(j), Contains("/objects/0/material") && Contains("no material named"));
    j = minimal();
    j["materials"] = {{"glass", {{"kt", 1.5}}}};
    REQUIRE_THAT(fx.error_of(j), Contains("/materials/glass/kt") && Contains("[0, 1]"));
    j = minimal();
    j["render"] = {{"method", "pathtrace"}};
    REQUIRE_THAT(fx.error_of(j), Contains("/render/method"));
    j = minimal();
    j["render"] = {{"lightmesh", {{"h", -1}}}};
    REQUIRE_THAT(fx.error_of(j), Contains("/render/lightmesh/h") && Contains("> 0"));
  }
  SECTION("missing and unreadable mesh files") {
    Json j = minimal();
    j["objects"][0]["mesh"] = "missing.obj";
    REQUIRE_THAT(fx.error_of(j), Contains("/objects/0/mesh") && Contains("missing.obj"));
    fs::create_directories(fx.dir / "adir.obj");
    j["objects"][0]["mesh"] = "adir.obj";
    REQUIRE_THAT(fx.error_of(j), Contains("/objects/0/mesh") && Contains("adir.obj"));
  }
  SECTION("garbled mesh, index out of range, NaN and inf") {
    Json j = minimal();
    write_text(fx.dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 9\n");
    j["objects"][0]["mesh"] = "bad.obj";
    REQUIRE_THAT(fx.error_of(j), Contains("bad.obj") && Contains("/objects/0/mesh"));
    write_text(fx.dir / "bad.obj", "v 0 0 0\nv 1 nan 0\nv 0 0 1\nf 1 2 3\n");
    REQUIRE_THAT(fx.error_of(j), Contains("bad.obj"));
    write_text(fx.dir / "bad.obj", "v 0 0 0\nv 1 inf 0\nv 0 0 1\nf 1 2 3\n");
    REQUIRE_THAT(fx.error_of(j), Contains("bad.obj"));
    write_text(fx.dir / "bad.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n");
    j["objects"][0]["mesh"] = "bad.off";
    REQUIRE_THAT(fx.error_of(j), Contains("bad.off"));
  }
  SECTION("empty scenes") {
    Json j = minimal();
    j["objects"] = Json::array();
    REQUIRE_THAT(fx.error_of(j), Contains("/objects") && Contains("no triangles"));
    j = minimal();
    j["lights"] = Json::array();
    REQUIRE_THAT(fx.error_of(j), Contains("/lights") && Contains("no lights"));
    write_obj(fx.dir / "flat.obj", {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
    j = minimal();
    j["objects"][0]["mesh"] = "flat.obj";
    REQUIRE_THAT(fx.error_of(j), Contains("no triangles"));
  }
  SECTION("degenerate cameras") {
    Json j = minimal();
    j["camera"]["look_at"] = j["camera"]["eye"];
    REQUIRE_THAT(fx.error_of(j), Contains("/camera") && Contains("same point"));
    j = minimal();
    j["camera"]["up"] = {0, -4, -10};  // parallel to look_at - eye
    REQUIRE_THAT(fx.error_of(j), Contains("/camera/up") && Contains("parallel"));
    j = minimal();
    j["camera"]["fov_y_deg"] = 180;
    REQUIRE_THAT(fx.error_of(j), Contains("/camera/fov_y_deg"));
  }
}

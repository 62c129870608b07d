// Every error path of the scene and mesh loaders tells the user what to do:
// the messages that said only what was wrong now also say how to fix it
// (issue 7, "hostile input"). Each check names the file, the JSON path or
// line, and the advice.
#include <catch2/catch.hpp>

#include "core/error.h"
#include "core/mesh_io.h"
#include "core/scene.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

Json minimal() {
  return minimal_scene();
}

std::string load_error(const fs::path& f, bool mesh = false) {
  try {
    if (mesh)
      load_mesh(f);
    else
      load_scene(f);
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("expected an InputError from " << f);
  return "";
}

}  // namespace

TEST_CASE("hard.messages: scene errors say what to do", "[hard][errors]") {
  TempDir d("messages");
  write_quad_obj(d / "quad.obj", 1.0);
  const fs::path f = d / "scene.json";
  const std::string file = f.string();
  auto error_of = [&](const Json& j) {
    write_text(f, j.dump());
    return load_error(f);
  };
  Json j = minimal();
  j["camera"]["width"] = 0;
  CHECK_THAT(error_of(j), Contains(file + ": /camera/width: must be in 1..65536 pixels, got 0"));
  j = minimal();
  j["camera"]["height"] = 70000;
  CHECK_THAT(error_of(j), Contains("/camera/height: must be in 1..65536 pixels, got 70000"));
  j = minimal();
  j["camera"]["look_at"] = {0, 2, 5};
  CHECK_THAT(error_of(j),
             Contains("/camera: eye and look_at are the same point") && Contains("move look_at"));
  j = minimal();
  j["camera"]["up"] = {0, 0, 0};
  CHECK_THAT(error_of(j),
             Contains("/camera/up: up is the zero vector; give") && Contains("[0, 1, 0]"));
  j = minimal();
  j["render"] = {{"lightmesh", {{"r_over_h", -1}}}};
  CHECK_THAT(error_of(j), Contains("/render/lightmesh/r_over_h: must be > 0 (the default is 2.1)"));
  j = minimal();
  j["objects"][0]["material"] = "steel";
  CHECK_THAT(error_of(j), Contains("/objects/0/material: no material named \"steel\"") &&
                              Contains("define it there or give the material inline"));
  j = minimal();
  j["objects"][0]["transform"] = {{{"scale", 1e300}}};
  CHECK_THAT(error_of(j), Contains("/objects/0/transform: vertex 0 of") &&
                              Contains("use a smaller scale or translation"));
  j = minimal();
  j["objects"][0]["mesh"] = "missing.obj";
  CHECK_THAT(error_of(j), Contains("/objects/0/mesh") && Contains("missing.obj: cannot open") &&
                              Contains("check the path"));
  // Zero-area only: the scene has nothing to render.
  write_obj(d / "flat.obj", {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
  j = minimal();
  j["objects"][0]["mesh"] = "flat.obj";
  CHECK_THAT(error_of(j), Contains("/objects: the scene has no triangles") &&
                              Contains("add an object whose mesh has faces"));
  // Raw text: JSON that nlohmann reads as infinity, a bad dotted key, an
  // out-of-range integer.
  write_text(f, minimal().dump().replace(0, 1, "{\"ambient\": 1e999, "));
  CHECK_THAT(load_error(f), Contains(file + ":1:13: malformed JSON: number overflow parsing "
                                            "'1e999'") &&
                                Contains("give a finite value"));
  write_text(f, minimal().dump().replace(0, 1, "{\"render.\": 1, "));
  CHECK_THAT(load_error(f), Contains("malformed dotted key: each dot needs a key name"));
  j = minimal();
  j["max_depth"] = 1e12;
  CHECK_THAT(error_of(j), Contains("/max_depth: integer 1000000000000 is out of range (at most"));
  write_text(d / "missing.json", "");
  fs::remove(d / "missing.json");
  CHECK_THAT(load_error(d / "missing.json"),
             Contains("missing.json: cannot open the scene file") && Contains("check the path"));
}

TEST_CASE("hard.messages: mesh errors say what to do", "[hard][errors]") {
  TempDir d("meshmsg");
  auto write = [&](const char* name, const std::string& text) {
    write_text(d / name, text);
    return d / name;
  };
  const fs::path nofmt = write("a.ply", "ply\nelement vertex 0\nend_header\n");
  CHECK_THAT(load_error(nofmt, true), Contains("a.ply:3: the PLY header has no 'format' line; add "
                                               "'format ascii 1.0'"));
  const fs::path orphan = write("b.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n");
  CHECK_THAT(load_error(orphan, true),
             Contains("b.ply:3: 'property' before any 'element' line; declare the element"));
  const fs::path unknown = write("c.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n");
  CHECK_THAT(load_error(unknown, true),
             Contains("c.ply:3: unknown PLY header line starting with 'elemnt'; a header line is "
                      "one of format, element"));
  const fs::path big = write("d.off", "OFF\n5000000000 1 0\n");
  CHECK_THAT(load_error(big, true),
             Contains("d.off:2: 5000000000 vertices is more than this reader supports (at most "
                      "4294967295 per mesh); split the mesh"));
  const fs::path bigply =
      write("e.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\nproperty float x\n"
            "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
            "vertex_indices\nend_header\n");
  CHECK_THAT(load_error(bigply, true), Contains("e.ply: 5000000000 vertices is more than this "
                                                "reader supports (at most 4294967295 per mesh)"));
}

// The `lmm` program as other tools script it: the contract spellings, the
// statistics JSON, exit codes, and no output file after a failure.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <thread>

#include "core/image.h"
#include "core/metrics.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Json = nlohmann::json;
using Catch::Matchers::Contains;

namespace {

fs::path write_scene(const TempDir& d) {
  write_quad_obj(d / "quad.obj", 5.0);
  write_box_obj(d / "box.obj", {-0.5, 0, -0.5}, {0.5, 1, 0.5});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 3, 6}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 45},
           {"width", 40},
           {"height", 30}}},
         {"lights", {{{"type", "point"}, {"position", {2, 5, 1}}, {"intensity", 1}}}},
         {"objects", {{{"mesh", "quad.obj"}}, {{"mesh", "box.obj"}}}},
         {"output", {{"encoding", "srgb"}}},
         {"render", {{"method", "rt"}}}};
  write_text(d / "scene.json", j.dump());
  return d / "scene.json";
}

}  // namespace

TEST_CASE("cli: render writes the image and the statistics JSON", "[cli]") {
  TempDir d("cli");
  fs::path scene = write_scene(d);
  std::string err;
  int rc =
      run_lmm(fmt::format("render {} -o {} --size 24x16 --threads 2 --method rt --stats-json {}",
                          scene.string(), (d / "out.png").string(), (d / "stats.json").string()),
              &err);
  INFO(err);
  REQUIRE(rc == 0);
  Image img = read_image(d / "out.png");
  REQUIRE(img.width == 24);
  REQUIRE(img.height == 16);
  Json st = Json::parse(read_text(d / "stats.json"));
  REQUIRE(st["render_s"].get<double>() > 0.0);
  REQUIRE(st["triangles"].get<int>() == 14);
  REQUIRE(st["rays"]["primary"].get<int>() == 24 * 16);
  for (const char* stage : {"load", "bvh.build", "camera.depth", "shade", "write"})
    REQUIRE(st["stages"].contains(stage));
  double sum = st["stages"]["camera.depth"].get<double>() + st["stages"]["shade"].get<double>();
  REQUIRE(st["render_s"].get<double>() == Approx(sum).margin(1e-3));
  // Statistics go to stderr unless --quiet.
  REQUIRE_THAT(err, Contains("Statistics") && Contains("camera.depth"));
  REQUIRE(run_lmm(fmt::format("render {} -o {} --quiet", scene.string(), (d / "q.pfm").string()),
                  &err) == 0);
  REQUIRE(err.empty());
  REQUIRE(read_image(d / "q.pfm").width == 40);
}

TEST_CASE("cli: errors exit non-zero and leave no output file", "[cli][errors]") {
  TempDir d("clierr");
  fs::path scene = write_scene(d);
  std::string err;
  SECTION("unsupported extension") {
    REQUIRE(run_lmm(fmt::format("render {} -o {}", scene.string(), (d / "out.bmp").string()),
                    &err) != 0);
    REQUIRE_THAT(err, Contains("out.bmp") && Contains(".png, .pfm or .exr"));
    REQUIRE_FALSE(fs::exists(d / "out.bmp"));
  }
  SECTION("missing scene") {
    REQUIRE(
        run_lmm(fmt::format("render {} -o {}", (d / "none.json").string(), (d / "o.png").string()),
                &err) != 0);
    REQUIRE_THAT(err, Contains("none.json"));
    REQUIRE_FALSE(fs::exists(d / "o.png"));
  }
  SECTION("bad scene") {
    write_text(d / "bad.json", "{\"format\": \"whitted-scene-1\", \"camera\": 3}");
    REQUIRE(
        run_lmm(fmt::format("render {} -o {}", (d / "bad.json").string(), (d / "o.png").string()),
                &err) != 0);
    REQUIRE_THAT(err, Contains("bad.json") && Contains("/camera"));
    REQUIRE_FALSE(fs::exists(d / "o.png"));
  }
  SECTION("a wrong LMM_EMBREE_MAX_ISA") {
    // Embree itself would ignore the name and use its best ISA.
    ::setenv("LMM_EMBREE_MAX_ISA", "avx3", 1);
    const int rc =
        run_lmm(fmt::format("render {} -o {}", scene.string(), (d / "o.png").string()), &err);
    ::unsetenv("LMM_EMBREE_MAX_ISA");
    REQUIRE(rc != 0);
    REQUIRE_THAT(err, Contains("LMM_EMBREE_MAX_ISA=avx3") && Contains("avx2"));
    REQUIRE_FALSE(fs::exists(d / "o.png"));
    ::setenv("LMM_EMBREE_MAX_ISA", "avx2", 1);  // a right one renders
    const int ok =
        run_lmm(fmt::format("render {} -o {}", scene.string(), (d / "o.png").string()), &err);
    ::unsetenv("LMM_EMBREE_MAX_ISA");
    REQUIRE(ok == 0);
    REQUIRE(fs::exists(d / "o.png"));
  }
  SECTION("bad --size and unknown option") {
    REQUIRE(
        run_lmm(fmt::format("render {} -o {} --size 12by5", scene.string(), (d / "o.png").string()),
                &err) != 0);
    REQUIRE_THAT(err, Contains("--size"));
    REQUIRE(
        run_lmm(fmt::format("render {} -o {} --methd rt", scene.string(), (d / "o.png").string()),
                &err) != 0);
    REQUIRE_FALSE(fs::exists(d / "o.png"));
  }
  SECTION("an option given empty is refused, not read as absent") {
    // Each would otherwise fall back to the scene's or the default setting.
    for (const char* opt : {"--visibility", "--camera-depth", "--size", "--stats-json"}) {
      INFO(opt);
      REQUIRE(run_lmm(fmt::format("render {} -o {} --method lmm --h 1 {} ''", scene.string(),
                                  (d / "o.png").string(), opt),
                      &err) != 0);
      REQUIRE_THAT(err, Contains(std::string(opt) + ": is empty; give"));
      REQUIRE_FALSE(fs::exists(d / "o.png"));
    }
    REQUIRE(run_lmm(fmt::format("render {} -o ''", scene.string()), &err) != 0);
    REQUIRE_THAT(err, Contains("--output: is empty; give a file name"));
    REQUIRE(run_lmm(fmt::format("render {} -o {} --method rt -q", scene.string(),
                                (d / "a.pfm").string())) == 0);
    REQUIRE(run_lmm(fmt::format("compare {} {} --heatmap ''", (d / "a.pfm").string(),
                                (d / "a.pfm").string()),
                    &err) != 0);
    REQUIRE_THAT(err, Contains("--heatmap: is empty; give a file name"));
    // An embree option with no value is not "all cores".
    REQUIRE(run_lmm(fmt::format("render {} -o {} --method lmm --h 1 --module-options threads=",
                                scene.string(), (d / "o.png").string()),
                    &err) != 0);
    REQUIRE_THAT(err, Contains("option threads=: give a whole number of BVH build threads"));
    REQUIRE_FALSE(fs::exists(d / "o.png"));
  }
  SECTION("a grid step or radius that is not a positive number") {
    for (const char* bad : {"--h -1", "--h 0", "--h abc", "--r-over-h inf"}) {
      INFO(bad);
      REQUIRE(
          run_lmm(fmt::format("render {} -o {} {}", scene.string(), (d / "o.png").string(), bad),
                  &err) != 0);
      // The option, the value and what it must be, in one short line.
      const std::string opt = std::string(bad).substr(0, std::string(bad).find(' '));
      const std::string value = std::string(bad).substr(std::string(bad).find(' ') + 1);
      REQUIRE_THAT(err, Contains(opt + ": must be a positive number, got " + value));
      REQUIRE(err.size() < 200);
      REQUIRE_FALSE(fs::exists(d / "o.png"));
    }
    REQUIRE(run_lmm(fmt::format("bench --quick --h 2,0 --out {}", (d / "b").string()), &err) != 0);
    REQUIRE_THAT(err, Contains("--h: must be a positive number, got 0"));
    REQUIRE_FALSE(fs::exists(d / "b"));
  }
  SECTION("missing output directory") {
    REQUIRE(run_lmm(fmt::format("render {} -o {}", scene.string(), (d / "no/dir/o.png").string()),
                    &err) != 0);
    REQUIRE_THAT(err, Contains("does not exist"));
  }
}

TEST_CASE("cli: --threads above the core count runs that many, the image unchanged",
          "[cli][threads]") {
  TempDir d("cli_threads");
  const fs::path scene = write_scene(d);
  // Twice the cores: TBB's pool was capped at the core count, the arena ran
  // on fewer threads than the statistics said, and TBB warned on stderr.
  const int many = std::min(1024, 2 * int(std::max(1u, std::thread::hardware_concurrency())));
  std::string err;
  REQUIRE(run_lmm(fmt::format(
                      "render {} -o {} --method lmm --h 0.5 --threads {} -q --stats-json {}",
                      scene.string(), (d / "many.pfm").string(), many, (d / "many.json").string()),
                  &err) == 0);
  CHECK(err.find("TBB Warning") == std::string::npos);
  CHECK(Json::parse(read_text(d / "many.json"))["threads"] == many);
  REQUIRE(run_lmm(fmt::format("render {} -o {} --method lmm --h 0.5 --threads 1 -q", scene.string(),
                              (d / "one.pfm").string())) == 0);
  CHECK(compare_images(read_image(d / "one.pfm"), read_image(d / "many.pfm")).max_abs == 0.0);
}

TEST_CASE("cli: the light mesh's benchmark switches with a method that has none are refused",
          "[cli][errors]") {
  TempDir d("cliswitch");
  const fs::path scene = write_scene(d);
  const std::string out = (d / "o.png").string();
  for (const char* opt : {"--no-fill-streams", "--no-one-value"})
    for (const char* method : {"--method rt", "--method area", "--method lmm --penumbra light"}) {
      INFO(opt << " " << method);
      std::string err;
      CHECK(run_lmm(fmt::format("render {} -o {} --h 0.5 {} {}", scene.string(), out, method, opt),
                    &err) == 1);
      CHECK_THAT(err, Contains(opt) && Contains("--penumbra fixed only"));
      CHECK_FALSE(fs::exists(out));
    }
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --h 0.5 --method lmm --no-fill-streams "
                              "--no-one-value -q",
                              scene.string(), out),
                  &err) == 0);
  CHECK(fs::exists(out));
}

TEST_CASE("cli: --origin and --secondary override render.lightmesh.origin and .secondary",
          "[cli]") {
  TempDir d("cliorigin");
  const fs::path scene = write_scene(d);
  Json j = Json::parse(read_text(scene));
  // A mirror box lit from behind: its front reflects the box's shadow on the
  // floor, where the secondary switch shows.
  j["objects"][1]["material"] = {{"kd", 0.2}, {"ks", 0.7}};
  j["lights"][0]["position"] = {1, 4, -3};
  j["render"] = {{"method", "lmm"}, {"lightmesh", {{"h", 0.25}}}};
  write_text(d / "base.json", j.dump());
  Json keyed = j;
  keyed["render"]["lightmesh"]["origin"] = {0.1, 0.05, 0.2};
  keyed["render"]["lightmesh"]["secondary"] = false;
  write_text(d / "keyed.json", keyed.dump());
  std::string err;
  auto render = [&](const std::string& file, const std::string& args, const std::string& out) {
    const int rc =
        run_lmm(fmt::format("render {} -o {} --threads 2 --stats-json {} {}", (d / file).string(),
                            (d / out).string(), (d / (out + ".json")).string(), args),
                &err);
    INFO(err);
    REQUIRE(rc == 0);
    return read_image(d / out);
  };
  const Image by_keys = render("keyed.json", "", "keys.pfm");
  const Image by_options =
      render("base.json", "--origin 0.1,0.05,0.2 --secondary false", "options.pfm");
  REQUIRE(by_keys.rgb == by_options.rgb);  // the same render, bit for bit
  // The grid goes through the given point: its reported corner is that point
  // minus whole steps.
  const Json st = Json::parse(read_text(d / "options.pfm.json"));
  const double given[3] = {0.1, 0.05, 0.2};
  for (int i = 0; i < 3; ++i) {
    const double steps = (given[i] - st["lightmesh"]["origin"][size_t(i)].get<double>()) / 0.25;
    REQUIRE(steps == Approx(std::round(steps)).margin(1e-9));
  }
  // Each option changes the image on its own.
  const Image base = render("base.json", "", "base.pfm");
  const Image moved = render("base.json", "--origin 0.1,0.05,0.2", "moved.pfm");
  const Image flat = render("base.json", "--secondary false", "flat.pfm");
  const Image same = render("base.json", "--secondary true", "same.pfm");
  CHECK(compare_images(base, moved).rmse > 1e-4);
  CHECK(compare_images(base, flat).rmse > 1e-4);
  CHECK(base.rgb == same.rgb);
  // Bad values: the option, the value and what to give, and no image.
  for (const char* bad : {"--origin 1,2", "--origin 1,nan,0", "--origin 1e13,0,0", "--origin 1,,2",
                          "--origin \"\"", "--secondary maybe"}) {
    INFO(bad);
    REQUIRE(run_lmm(fmt::format("render {} -o {} {}", (d / "base.json").string(),
                                (d / "bad.png").string(), bad),
                    &err) != 0);
    REQUIRE_THAT(err, Contains(std::string(bad).substr(0, std::string(bad).find(' '))));
    REQUIRE_FALSE(fs::exists(d / "bad.png"));
  }
}

TEST_CASE("cli: an output that is an input or another output is refused, the files untouched",
          "[cli][errors]") {
  TempDir d("clioverwrite");
  const fs::path scene = write_scene(d);
  const std::string scene_text = read_text(scene), mesh_text = read_text(d / "box.obj");
  std::string err;
  // The scene file, one of its meshes, the model given to --print-scene, and
  // -o and --stats-json naming one file.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {fmt::format("render {} -o {} --stats-json {}", scene.string(), (d / "o.png").string(),
                   scene.string()),
       "--stats-json"},
      {fmt::format("render {} -o {} --stats-json {}", scene.string(), (d / "o.png").string(),
                   (d / "box.obj").string()),
       "that is an input of this render"},
      {fmt::format("render {} --print-scene {}", (d / "box.obj").string(),
                   (d / "box.obj").string()),
       "--print-scene"},
      {fmt::format("render {} -o {} --stats-json {}", scene.string(), (d / "same.png").string(),
                   (d / "same.png").string()),
       "one file for two outputs"},
  };
  for (const auto& [args, message] : cases) {
    INFO(args);
    REQUIRE(run_lmm(args, &err) != 0);
    REQUIRE_THAT(err, Contains(message));
    REQUIRE(read_text(scene) == scene_text);
    REQUIRE(read_text(d / "box.obj") == mesh_text);
    REQUIRE_FALSE(fs::exists(d / "o.png"));
    REQUIRE_FALSE(fs::exists(d / "same.png"));
  }
  // A glTF's external buffer is an input too.
  const fs::path corpus = "/usr/share/assimp/models/glTF2/BoxTextured-glTF";
  REQUIRE(fs::is_regular_file(corpus / "BoxTextured0.bin"));  // assimp-testmodels
  fs::copy_file(corpus / "BoxTextured.gltf", d / "box.gltf");
  fs::copy_file(corpus / "BoxTextured0.bin", d / "BoxTextured0.bin");
  const std::string bin = read_text(d / "BoxTextured0.bin");
  for (const char* option : {"--print-scene", "--stats-json"}) {
    INFO(option);
    const std::string out = std::string(option) == "--stats-json"
                                ? fmt::format("-o {} ", (d / "o.png").string())
                                : std::string();
    REQUIRE(run_lmm(fmt::format("render {} {}{} {}", (d / "box.gltf").string(), out, option,
                                (d / "BoxTextured0.bin").string()),
                    &err) != 0);
    REQUIRE_THAT(err, Contains("that is an input of this render"));
    REQUIRE(read_text(d / "BoxTextured0.bin") == bin);
  }
}

TEST_CASE("cli: errors name where a value came from: the scene's key or the option",
          "[cli][errors]") {
  TempDir d("clisource");
  const fs::path scene = write_scene(d);
  Json j = Json::parse(read_text(scene));
  j["render"] = {{"method", "lmm"}, {"lightmesh", {{"h", 0.5}}}, {"visibility", "nope"}};
  write_text(d / "vis.json", j.dump());
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {}", (d / "vis.json").string(), (d / "o.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("vis.json: render.visibility nope: no such module"));
  REQUIRE(run_lmm(fmt::format("render {} -o {} --visibility nope2", (d / "vis.json").string(),
                              (d / "o.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("--visibility nope2: no such module"));
  // A scene key given empty is refused (it matched a module without an
  // alias: embree, in silence), and a camera-depth module that has no such
  // stage is named by the key it came from.
  for (const char* key : {"visibility", "camera_depth"}) {
    INFO(key);
    Json e = j;
    e["render"]["visibility"] = "embree";
    e["render"][key] = "";
    write_text(d / "empty.json", e.dump());
    REQUIRE(
        run_lmm(fmt::format("render {} -o {}", (d / "empty.json").string(), (d / "o.png").string()),
                &err) != 0);
    REQUIRE_THAT(err, Contains(fmt::format("empty.json: /render/{}: is empty", key)));
  }
  Json m = j;
  m["objects"][0]["mesh"] = "";
  write_text(d / "mesh.json", m.dump());
  REQUIRE(
      run_lmm(fmt::format("render {} -o {}", (d / "mesh.json").string(), (d / "o.png").string()),
              &err) != 0);
  REQUIRE_THAT(err, Contains("mesh.json: /objects/0/mesh: is empty; name a mesh file"));
  j["render"]["visibility"] = "embree";
  j["render"]["camera_depth"] = "reference";
  write_text(d / "depth.json", j.dump());
  REQUIRE(
      run_lmm(fmt::format("render {} -o {}", (d / "depth.json").string(), (d / "o.png").string()),
              &err) != 0);
  REQUIRE_THAT(err, Contains("depth.json: render.camera_depth reference: module reference has no "
                             "camera-depth stage"));
  // A model's vertex beyond the coordinate bound is named as a vertex, not
  // as the default camera derived from it.
  write_text(d / "big.obj", "v 0 0 0\nv 1e13 0 0\nv 0 1 0\nf 1 2 3\n");
  REQUIRE(run_lmm(fmt::format("render {} -o {}", (d / "big.obj").string(), (d / "o.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("big.obj: vertex 1 (numbered from 0): x = 1e+13 is beyond"));
  REQUIRE_FALSE(fs::exists(d / "o.png"));
}

TEST_CASE("cli: a file that is neither a scene nor a model this build reads says so",
          "[cli][errors]") {
  TempDir d("cliformat");
  write_text(d / "model.xyz", "3D binary junk\n");
  std::string err;
  REQUIRE(
      run_lmm(fmt::format("render {} -o {}", (d / "model.xyz").string(), (d / "o.png").string()),
              &err) != 0);
  REQUIRE_THAT(err, Contains("model.xyz") && Contains("malformed JSON") &&
                        Contains("'.xyz' is not a model format this build reads"));
  // A .json scene's syntax error stays the plain JSON message.
  write_text(d / "bad.json", "{ nope");
  REQUIRE(run_lmm(fmt::format("render {} -o {}", (d / "bad.json").string(), (d / "o.png").string()),
                  &err) != 0);
  REQUIRE_THAT(err, Contains("malformed JSON") && !Contains("model format"));
  REQUIRE_FALSE(fs::exists(d / "o.png"));
}

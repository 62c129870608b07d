// Hostile input, round two (issue 18): values the validator used to accept
// and that then crashed Embree, overflowed the stack, grew without bound or
// gave a silent wrong answer. Each now gets a finite result or one line that
// names the key and says what to do, with exit 1 and no output file.
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>

#include "core/error.h"
#include "core/scene.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

// `lmm render` of scene `j` (written beside quad.obj in `d`) with `args`:
// the exit code, stderr in `err`; the output must not exist after a failure.
int render_cli(const TempDir& d, const Json& j, const std::string& args, std::string* err) {
  write_quad_obj(d / "quad.obj", 2.0);
  write_text(d / "scene.json", j.dump());
  const fs::path out = d / "out.pfm";
  const int rc = run_lmm(
      fmt::format("render {} -o {} --quiet {}", (d / "scene.json").string(), out.string(), args),
      err);
  if (rc != 0) CHECK_FALSE(fs::exists(out));
  return rc;
}

std::string load_error(const TempDir& d, const Json& j) {
  write_quad_obj(d / "quad.obj", 2.0);
  write_text(d / "scene.json", j.dump());
  try {
    load_scene(d / "scene.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("hard.input: coordinates beyond what the float kernels trace are refused",
          "[hard][input][errors]") {
  TempDir d("far");
  std::string err;
  Json j = minimal_scene();
  j["lights"][0]["position"] = {3.5e38, 10, 5};
  for (const char* method : {"rt", "lmm --h 0.5"}) {
    INFO(method);
    CHECK(render_cli(d, j, fmt::format("--method {}", method), &err) == 1);
    CHECK_THAT(err, Contains("/lights/0/position/0: 3.5e+38 is beyond the largest coordinate "
                             "lmm traces (|x| <= 1e+12, docs/input-limits.md); move the scene "
                             "closer to the origin"));
  }
  j = minimal_scene();
  j["camera"]["eye"] = {1e19, 5e18, 9e18};
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err, Contains("/camera/eye/0: 1e+19 is beyond the largest coordinate"));
  j = minimal_scene();
  j["camera"]["eye"] = {1e308, 0, 0};
  CHECK_THAT(load_error(d, j),
             Contains("/camera/eye/0: 1e+308 is beyond") && !Contains("same point"));
  j = minimal_scene();
  j["camera"]["look_at"] = {0, -2e12, 0};
  CHECK_THAT(load_error(d, j), Contains("/camera/look_at/1: -2e+12 is beyond"));
  j = minimal_scene();
  j["objects"][0]["transform"] = {{{"translate", {0, 0, 5e12}}}};
  CHECK_THAT(load_error(d, j), Contains("/objects/0/transform: vertex 0 of") &&
                                   Contains("is at z = 5e+12, beyond") &&
                                   Contains("use a smaller scale or translation"));
  // At the bound itself the scene renders (a finite image, exit 0).
  j = minimal_scene();
  j["lights"][0]["position"] = {0, 1e12, 0};
  CHECK(render_cli(d, j, "--method rt", &err) == 0);
}

TEST_CASE("hard.input: an index of refraction that float cannot square is refused",
          "[hard][input][errors]") {
  TempDir d("ior");
  std::string err;
  Json j = minimal_scene();
  j["objects"][0]["material"] = {{"kt", 0.9}, {"ior", 1e20}};
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err,
             Contains("/objects/0/material/ior: must be in [0.0001, 10000] (Snell's law squares "
                      "it in float), got 1e+20"));
  j["objects"][0]["material"]["ior"] = 1e-20;
  CHECK_THAT(load_error(d, j), Contains("/objects/0/material/ior: must be in [0.0001, 10000]"));
  for (double ior : {1e-4, 1e4}) {  // the bounds themselves are traced
    j["objects"][0]["material"]["ior"] = ior;
    CHECK(render_cli(d, j, "--method rt", &err) == 0);
  }
}

TEST_CASE("hard.input: deeply nested JSON is refused, not a stack overflow",
          "[hard][input][errors]") {
  TempDir d("deep");
  std::string err;
  for (int depth : {65, 30000, 100000}) {
    INFO(depth);
    write_text(d / "scene.json", std::string(size_t(depth), '[') + std::string(size_t(depth), ']'));
    CHECK(
        run_lmm(fmt::format("render {} -o {}", (d / "scene.json").string(), (d / "o.png").string()),
                &err) == 1);
    CHECK_THAT(err, Contains("scene.json:1:65: malformed JSON: arrays and objects nested more "
                             "than 64 deep"));
    CHECK_FALSE(fs::exists(d / "o.png"));
  }
  // The same depth of objects, through a dotted key (expand_dotted_keys).
  // One key of 100,000 dots: shallow text, 100,000 levels once expanded.
  std::string key = "a";
  for (int i = 0; i < 100000; ++i) key += ".a";
  write_text(d / "scene.json", "{\"" + key + "\": 1}");
  try {
    load_scene(d / "scene.json");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(), Contains("nested more than 64 deep (a dot in a key counts as a level)"));
  }
}

namespace {

// A closed glass box (the default scene's glass: ks 0.08, kt 0.88 unless
// given) in a closed mirror room (ks 0.9) around the camera and the light:
// every ray that leaves the glass meets a mirror, so each hit on the glass
// branches and no branch escapes.
Json glass_scene(const TempDir& d, int max_depth, double ks, double kt) {
  write_box_obj(d / "box.obj", {-1, 0, -1}, {1, 2, 1});
  write_box_obj(d / "room.obj", {-4, -1, -4}, {4, 6, 8});
  Json j = minimal_scene();
  j["max_depth"] = max_depth;
  j["camera"]["eye"] = {0, 1, 5};
  j["camera"]["look_at"] = {0, 1, 0};
  j["objects"].push_back(
      {{"mesh", "box.obj"}, {"material", {{"kd", 0.03}, {"ks", ks}, {"kt", kt}, {"ior", 1.5}}}});
  j["objects"].push_back({{"mesh", "room.obj"}, {"material", {{"kd", 0.04}, {"ks", 0.9}}}});
  return j;
}

}  // namespace

TEST_CASE("hard.input: max_depth 64 through glass is bounded by the branch weight",
          "[hard][input]") {
  TempDir d("tree");
  std::string err;
  // Without the weight cutoff this tree has up to 2^65 nodes a pixel: it ran
  // past 20 s and was stopped; with it, 34,876 secondary rays for 48 pixels.
  Json j = glass_scene(d, 64, 0.08, 0.88);
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* method : {"rt", "lmm --h 0.5"}) {
    INFO(method);
    REQUIRE(
        render_cli(d, j,
                   fmt::format("--method {} --stats-json {}", method, (d / "stats.json").string()),
                   &err) == 0);
    const Json st = Json::parse(read_text(d / "stats.json"));
    const double secondary =
        st["rays"]["reflection"].get<double>() + st["rays"]["refraction"].get<double>();
    // The bound of core/ray_tree.h for these materials, per pixel.
    CHECK(secondary <= 48 * 2473929.0);
    CHECK(secondary > 48 * 5.0);
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 60.0);
  // ks = kt = 0.99 keeps every branch above the cutoff: refused up front.
  j = glass_scene(d, 64, 0.99, 0.99);
  fs::remove(d / "out.pfm");
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err, Contains("/max_depth: 64: a pixel's ray tree could grow to") &&
                      Contains("lower max_depth to 23 or less"));
}

TEST_CASE("hard.input: devices, FIFOs and directories are not read as input files",
          "[hard][input][errors]") {
  TempDir d("devices");
  std::string err;
  Json j = minimal_scene();
  const auto t0 = std::chrono::steady_clock::now();
  fs::create_symlink("/dev/zero", d / "zero.obj");
  fs::create_symlink("/dev/urandom", d / "urandom.ply");
  REQUIRE(::mkfifo((d / "fifo.obj").c_str(), 0600) == 0);
  for (const char* mesh : {"zero.obj", "urandom.ply", "fifo.obj"}) {
    INFO(mesh);
    j["objects"][0]["mesh"] = mesh;
    CHECK(render_cli(d, j, "--method rt", &err) == 1);
    CHECK_THAT(err, Contains("/objects/0/mesh") && Contains("not a regular file; check the path"));
  }
  write_text(d / "scene.json", "{}");
  // `lmm render X.obj` renders the mesh as a model (docs/scenes-gltf.md): a
  // FIFO named so is refused as a mesh file; one named .json as a scene.
  CHECK(run_lmm(fmt::format("render {} -o {}", (d / "fifo.obj").string(), (d / "o.png").string()),
                &err) == 1);
  CHECK_THAT(err, Contains((d / "fifo.obj").string() + ": cannot read mesh file: it is a FIFO"));
  CHECK_FALSE(fs::exists(d / "o.png"));
  REQUIRE(::mkfifo((d / "fifo.json").c_str(), 0600) == 0);
  for (std::string scene :
       {std::string("/dev/zero"), (d / "fifo.json").string(), d.path.string()}) {
    INFO(scene);
    CHECK(run_lmm(fmt::format("render {} -o {}", scene, (d / "o.png").string()), &err) == 1);
    CHECK_THAT(err, Contains(scene + ": cannot read the scene file: it is a") &&
                        Contains("not a regular file"));
    CHECK_FALSE(fs::exists(d / "o.png"));
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 10.0);
}

TEST_CASE("hard.input: a render that cannot fit in memory is refused before it starts",
          "[hard][input][errors]") {
  TempDir d("memory");
  std::string err;
  const Json j = minimal_scene();
  // 65536^2 pixels: 190 GB of hit buffer and image, more than any test machine.
  CHECK(render_cli(d, j, "--method rt --size 65536x65536", &err) == 1);
  CHECK_THAT(err, Contains("a 65536x65536 render would need about") &&
                      Contains("GB (image 51.5 GB, hit buffer 189 GB)") &&
                      Contains("use a smaller --size"));
  // The interpolation-set masks: (2·20 + 1)^3 bits a pixel, 145 GB at 4096^2.
  CHECK(render_cli(d, j, "--method lmm --h 0.5 --size 4096x4096 --r-over-h 20", &err) == 1);
  CHECK_THAT(err, Contains("interpolation sets 145 GB at r/h = 20") &&
                      Contains("use a smaller --size or --r-over-h"));
  for (const char* bad : {"0x0", "100000x100000", "99999x99999", "12345678901234567890x5"}) {
    INFO(bad);
    CHECK(render_cli(d, j, fmt::format("--size {}", bad), &err) == 1);
    CHECK_THAT(
        err, Contains(fmt::format("--size {}: width and height must be in 1..65536 pixels", bad)));
  }
  CHECK(render_cli(d, j, "--method lmm --h 0.5 --r-over-h 50", &err) == 1);
  CHECK_THAT(err, Contains("render.lightmesh.r_over_h (--r-over-h) = 50: at most 20"));
  CHECK(render_cli(d, j, "--method lmm --h 0.5 --r-over-h 1e6", &err) == 1);
  CHECK_THAT(err, Contains("= 1e+06: at most 20") && !Contains("larger h"));
}

TEST_CASE("hard.input: no silent wrong answers from NaN, infinite or far values",
          "[hard][input][errors]") {
  TempDir d("silent");
  std::string err;
  Json j = minimal_scene();
  REQUIRE(render_cli(d, j, "--method rt", &err) == 0);
  fs::rename(d / "out.pfm", d / "real.pfm");
  // An all-NaN PFM of the same size (8x6, little-endian).
  std::string pfm = "PF\n8 6\n-1.0\n";
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 8 * 6 * 3; ++i) pfm.append(reinterpret_cast<const char*>(&nan), 4);
  write_text(d / "nan.pfm", pfm);
  CHECK(run_lmm(fmt::format("compare {} {}", (d / "real.pfm").string(), (d / "nan.pfm").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("the second image has 144 values that are NaN or infinite (the first "
                           "at pixel (0, 0))"));
  for (const char* key : {"background", "ambient"}) {
    j = minimal_scene();
    j[key] = 1e308;
    CHECK_THAT(load_error(d, j),
               Contains(fmt::format("/{}: colour components must be <= 1e+09", key)));
  }
  j = minimal_scene();
  j["lights"][0]["intensity"] = 1e308;
  CHECK_THAT(load_error(d, j), Contains("/lights/0/intensity: colour components must be <= 1e+09"));
  j = minimal_scene();
  j["objects"][0]["material"] = {{"kd", 1e308}};
  CHECK_THAT(load_error(d, j), Contains("/objects/0/material/kd: colour components must be"));
  // Within the bounds, ks > 1 still overflows after enough bounces: refused
  // when the image is written, not written with +inf pixels.
  j = glass_scene(d, 12, 1e9, 0.5);
  j["ambient"] = 1e9;
  CHECK(render_cli(d, j, "--method rt", &err) == 1);
  CHECK_THAT(err, Contains("out.pfm: not written:") && Contains("pixel values are not finite"));
  // A lattice point so far away that double cannot place the nodes by h.
  j = minimal_scene();
  j["render"] = {{"lightmesh", {{"h", 0.25}, {"origin", {1e30, 0, 0}}}}};
  CHECK_THAT(load_error(d, j), Contains("/render/lightmesh/origin/0: 1e+30 is beyond"));
  j["render"]["lightmesh"]["origin"] = {1e11, 0, 0};
  CHECK(render_cli(d, j, "--method lmm", &err) == 1);
  CHECK_THAT(err, Contains((d / "scene.json").string() +
                           ": render.lightmesh.origin [1e+11, 0, 0]: too far from the origin for "
                           "h = 0.25") &&
                      Contains("give a node within 1.13e+09 units"));
  // Given on the command line, the option is named; with --penumbra light the
  // user's h is given, and the finer step the check is about beside it.
  j["render"]["lightmesh"].erase("origin");
  CHECK(render_cli(d, j, "--method lmm --penumbra light --origin 1e11,0,0", &err) == 1);
  CHECK_THAT(err, Contains("--origin [1e+11, 0, 0]: too far from the origin for h = 0.25 "
                           "(--penumbra light: its finest step is 0.0625)") &&
                      Contains("give a node within 2.81e+08 units"));
  j["render"]["lightmesh"]["origin"] = {1e9 + 0.125, 0, 0};  // on the lattice through 0.125
  CHECK(render_cli(d, j, "--method lmm", &err) == 0);
}

TEST_CASE("hard.input: outputs that are not regular files are refused before rendering",
          "[hard][input][errors]") {
  TempDir d("outputs");
  std::string err;
  const Json j = minimal_scene();
  REQUIRE(::mkfifo((d / "fifo.json").c_str(), 0600) == 0);
  CHECK(render_cli(d, j, fmt::format("--stats-json {}", (d / "fifo.json").string()), &err) == 1);
  CHECK_THAT(err, Contains("fifo.json: it exists and is a FIFO (named pipe), not a regular file"));
  CHECK(fs::is_fifo(d / "fifo.json"));
  REQUIRE(::mkfifo((d / "fifo.pfm").c_str(), 0600) == 0);
  CHECK(run_lmm(fmt::format("render {} -o {} --quiet", (d / "scene.json").string(),
                            (d / "fifo.pfm").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("fifo.pfm: it exists and is a FIFO (named pipe), not a regular file"));
  CHECK(fs::is_fifo(d / "fifo.pfm"));
  // A character device (as root, the rename would replace even /dev/null;
  // a copy of it is used here, made where mknod is allowed).
  if (::mknod((d / "null").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    CHECK(render_cli(d, j, fmt::format("--stats-json {}", (d / "null").string()), &err) == 1);
    CHECK_THAT(err, Contains("null: it exists and is a character device, not a regular file"));
    CHECK(fs::is_character_file(d / "null"));
  }
  // An unwritable stats path is found before the render: no image is left.
  CHECK(render_cli(d, j, fmt::format("--stats-json {}", (d / "no/s.json").string()), &err) == 1);
  CHECK_THAT(err, Contains("directory") && Contains("does not exist"));
  // A write-protected output is left as it is.
  write_text(d / "out.pfm", "keep");
  ::chmod((d / "out.pfm").c_str(), 0444);
  write_quad_obj(d / "quad.obj", 2.0);
  write_text(d / "scene.json", j.dump());
  CHECK(run_lmm(fmt::format("render {} -o {} --method rt", (d / "scene.json").string(),
                            (d / "out.pfm").string()),
                &err) == 1);
  CHECK_THAT(err, Contains("out.pfm: the file is write-protected"));
  CHECK(read_text(d / "out.pfm") == "keep");
  CHECK((fs::status(d / "out.pfm").permissions() & fs::perms::all) == fs::perms(0444));
  // A writable one keeps its mode when replaced.
  ::chmod((d / "out.pfm").c_str(), 0640);
  CHECK(run_lmm(fmt::format("render {} -o {} --method rt", (d / "scene.json").string(),
                            (d / "out.pfm").string()),
                &err) == 0);
  CHECK((fs::status(d / "out.pfm").permissions() & fs::perms::all) == fs::perms(0640));
}

TEST_CASE("hard.input: a failed bench leaves no empty folders", "[hard][input][errors]") {
  TempDir d("benchout");
  std::string err;
  CHECK(run_lmm(fmt::format("bench --quick --scenes nosuch --out {}", (d / "b").string()), &err) !=
        0);
  CHECK_FALSE(fs::exists(d / "b"));
  // An error after the folders are made (an unusable visibility module).
  CHECK(run_lmm(fmt::format("bench --quick --methods lmm+nosuch --out {}", (d / "c").string()),
                &err) != 0);
  CHECK_FALSE(fs::exists(d / "c" / "images"));
  CHECK_FALSE(fs::exists(d / "c"));
}

TEST_CASE("hard.input: SIGHUP and SIGQUIT clean up like SIGINT and SIGTERM", "[hard][input]") {
  TempDir d("signals");
  const fs::path scene = fs::path(LMM_SCENES_DIR) / "default.json";
  for (const char* sig : {"INT", "TERM", "HUP", "QUIT"}) {
    INFO(sig);
    // A render of several seconds, signalled while it runs.
    const std::string cmd = fmt::format(
        "cd {} && ({} render {} -o {} --size 1536x1536 --method lmm --threads 1 2>err.txt & "
        "pid=$!; sleep 0.7; kill -{} $pid; wait $pid; echo $? > rc.txt)",
        d.path.string(), LMM_BINARY, scene.string(), (d / "out.png").string(), sig);
    REQUIRE(std::system(cmd.c_str()) == 0);
    const int signo = std::string(sig) == "INT"    ? SIGINT
                      : std::string(sig) == "TERM" ? SIGTERM
                      : std::string(sig) == "HUP"  ? SIGHUP
                                                   : SIGQUIT;
    CHECK(std::stoi(read_text(d / "rc.txt")) == 128 + signo);
    CHECK_THAT(read_text(d / "err.txt"), Contains("lmm: interrupted; no output file was written"));
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(d.path)) left.push_back(e.path().filename());
    std::sort(left.begin(), left.end());
    CHECK(left == std::vector<std::string>{"err.txt", "rc.txt"});
    fs::remove(d / "core");  // SIGQUIT's default action, before the fix
  }
}

TEST_CASE("hard.input: an interrupted bench says its report is not complete", "[hard][input]") {
  TempDir d("bench_signal");
  // lmm bench --quick takes seconds; interrupted while its cells run it
  // must not claim, as lmm render does, that nothing was written.
  const std::string cmd = fmt::format(
      "cd {} && ({} bench --quick --repeat 3 --threads 1 --out b --cache-dir cache 2>err.txt & "
      "pid=$!; sleep 1.5; kill -INT $pid; wait $pid; echo $? > rc.txt)",
      d.path.string(), LMM_BINARY);
  REQUIRE(std::system(cmd.c_str()) == 0);
  const std::string err = read_text(d / "err.txt");
  INFO(err);
  REQUIRE(std::stoi(read_text(d / "rc.txt")) == 128 + SIGINT);
  CHECK_THAT(err, Contains("lmm: interrupted; no file was left half-written, but the report is "
                           "not: --out holds only the pictures made so far"));
  CHECK_FALSE(fs::exists(d / "b" / "results.md"));
}

TEST_CASE("hard.input: messages name the real problem", "[hard][input][errors]") {
  TempDir d("msgs");
  std::string err;
  Json j = minimal_scene();
  j["render"] = {{"method", "rt"}};
  CHECK(render_cli(d, j, "--threads abc", &err) != 0);
  CHECK_THAT(err, Contains("--threads: must be a whole number in 1..1024, got abc"));
  // A triangle with edges of 1e10 has an area (its float |n|^2 overflowed).
  write_obj(d / "huge.obj", {{-1e10, 0, -1e10}, {1e10, 0, -1e10}, {0, 0, 1e10}}, {{0, 1, 2}});
  j["objects"][0]["mesh"] = "huge.obj";
  write_text(d / "scene.json", j.dump());
  const Scene s = load_scene(d / "scene.json");
  CHECK(s.dropped_degenerate == 0);
  CHECK(s.triangle_count() == 1);
  // The h that the refusal of a tiny h suggests is accepted.
  j = minimal_scene();
  CHECK(render_cli(d, j, "--method lmm --h 1e-9", &err) == 1);
  const size_t at = err.find("Use a larger h (e.g. ");
  REQUIRE(at != std::string::npos);
  const std::string h = err.substr(at + 21, err.find(')', at) - at - 21);
  INFO("suggested h " << h);
  CHECK(render_cli(d, j, "--method lmm --h " + h, &err) == 0);
}

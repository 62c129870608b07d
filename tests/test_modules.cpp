// The module contract as the host enforces it: discovery, selection, clear
// errors for bad files, and the reference module copied out of the tree and
// built against an installed lmm (find_package(lmm)) giving exactly the
// embree module's node visibility and the in-tree module's image.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <thread>

#include "core/embree/embree_kernel.h"
#include "core/error.h"
#include "core/image.h"
#include "core/metrics.h"
#include "core/scene.h"
#include "pipeline/host_rays.h"
#include "pipeline/module_registry.h"
#include "pipeline/tracer.h"
#include "pipeline/visibility_module.h"
#include "tests/test_util.h"

using namespace lmm;
using namespace lmm::test;
using Catch::Matchers::Contains;
using Json = nlohmann::json;

namespace {

std::string open_error(const fs::path& f) {
  try {
    open_module(f);
  } catch (const std::exception& e) {
    return e.what();
  }
  FAIL("expected open_module to fail for " << f);
  return "";
}

// The 8x8 camera of these tests' scenes.
Json camera8() {
  return {
      {"eye", {0, 3, 8}}, {"look_at", {0, 0, 0}}, {"fov_y_deg", 45}, {"width", 8}, {"height", 8}};
}

// A small opaque scene: a floor, two boxes and a tilted plate, two lights.
Scene small_scene(const TempDir& d) {
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "a.obj", {-1.3, 0.0, -0.7}, {0.4, 1.1, 0.9});
  write_box_obj(d / "b.obj", {1.1, 0.3, -2.0}, {2.2, 2.4, -0.6});
  Json j{{"format", "whitted-scene-1"},
         {"camera", camera8()},
         {"lights",
          {{{"type", "point"}, {"position", {2.3, 5.1, 1.7}}, {"intensity", 1}},
           {{"type", "point"}, {"position", {-3.1, 3.9, -2.2}}, {"intensity", 1}}}},
         {"objects",
          {{{"mesh", "floor.obj"}},
           {{"mesh", "a.obj"}},
           {{"mesh", "b.obj"}, {"transform", {{{"rotate_deg", {0, 23, 7}}}}}}}}};
  write_text(d / "scene.json", j.dump());
  return load_scene(d / "scene.json");
}

// Points on a lattice that is generic with respect to the scene's planes.
std::vector<glm::vec3> probe_points() {
  std::vector<glm::vec3> pts;
  for (int k = 0; k < 14; ++k)
    for (int j = 0; j < 9; ++j)
      for (int i = 0; i < 14; ++i)
        pts.push_back({-4.93f + 0.71f * i, 0.137f + 0.31f * j, -4.87f + 0.69f * k});
  return pts;
}

// The twelve panes (test_util.h) under point lights at `lights` (with
// `extra` objects), seen by an 8x8 camera, loaded.
Scene panes_scene(const TempDir& d, const std::vector<glm::vec3>& lights,
                  Json extra = Json::array()) {
  Json objs = twelve_panes(d.path);
  for (const Json& o : extra) objs.push_back(o);
  Json ls = Json::array();
  for (const glm::vec3& p : lights)
    ls.push_back({{"type", "point"}, {"position", {p.x, p.y, p.z}}, {"intensity", 1}});
  Json j{{"format", "whitted-scene-1"}, {"camera", camera8()}, {"lights", ls}, {"objects", objs}};
  write_text(d / "scene.json", j.dump());
  return load_scene(d / "scene.json");
}

// backends/README.md's "Build it out of tree", as a stranger runs it: this
// build installed to <d>/prefix, backends/reference copied alone to <d>/mine
// and built there with find_package(lmm) against the prefix. The commands
// are the README's, with its placeholders filled in. Returns the .so. (Two
// such tests running at once both rewrite <build>/install_manifest.txt, the
// list cmake --install leaves behind; nothing reads it.)
struct OutOfTreeModule {
  fs::path prefix, so;
};
OutOfTreeModule build_copy_against_installed_lmm(const TempDir& d) {
  const fs::path prefix = d / "prefix", mine = d / "mine", log = d / "commands.log";
  fs::copy(fs::path(LMM_SOURCE_DIR) / "backends/reference", mine, fs::copy_options::recursive);
  const std::string cmd = fmt::format(
      "{0} --install {1} --prefix {2} >{5} 2>&1 && "
      "{0} -S {3} -B {4} -DCMAKE_PREFIX_PATH={2} -DCMAKE_BUILD_TYPE=Release >>{5} 2>&1 && "
      "{0} --build {4} >>{5} 2>&1",
      LMM_CMAKE_COMMAND, LMM_BUILD_DIR, prefix.string(), mine.string(), (mine / "build").string(),
      log.string());
  const int rc = std::system(cmd.c_str());
  INFO(cmd << "\n" << read_text(log));
  REQUIRE(rc == 0);
  // The header, and the program the README's third command runs (the package
  // files were needed by the configure step above).
  REQUIRE(fs::exists(prefix / "include/lmm/lmm_module.h"));
  REQUIRE(fs::exists(prefix / "bin/lmm"));
  const fs::path so = mine / "build/lmm_module_reference.so";
  REQUIRE(fs::exists(so));
  return {prefix, so};
}

}  // namespace

TEST_CASE("modules: the build's folder holds embree and reference, both usable", "[modules]") {
  ModuleRegistry reg({LMM_MODULE_DIR});
  // Other modules (GPU ones) may sit beside them; those are tested elsewhere.
  std::vector<std::string> names;
  for (const ModuleInfo& m : reg.modules()) {
    if (m.name != "embree" && m.name != "reference") continue;
    names.push_back(m.name);
    REQUIRE(m.usable);
    REQUIRE(m.capabilities & LMM_CAP_TRANSPARENT_OCCLUDERS);
  }
  std::erase(names, "gl-shadowmap");  // built only where libepoxy is found
  REQUIRE(names == std::vector<std::string>{"embree", "reference"});
  REQUIRE(reg.select("embree", "--visibility").name == "embree");
}

TEST_CASE("modules: missing or unusable modules give errors that list the usable ones",
          "[modules][errors]") {
  ModuleRegistry reg({LMM_MODULE_DIR, fs::path(LMM_FIXTURE_DIR) / "lmm_test_unusable.so"});
  std::string e;
  try {
    reg.select("nosuch", "--visibility");
  } catch (const InputError& err) {
    e = err.what();
  }
  REQUIRE_THAT(e, Contains("--visibility nosuch") && Contains("no such module") &&
                      Contains("usable modules: embree, ") && Contains("reference"));
  e.clear();
  try {
    reg.select("unusable", "--visibility");
  } catch (const InputError& err) {
    e = err.what();
  }
  REQUIRE_THAT(e,
               Contains("unusable here") && Contains("no frobnicator found") && Contains("embree"));

  // A file named for the module that failed to load: its reason, not "no such".
  TempDir d("failed_name");
  fs::copy_file(fs::path(LMM_FIXTURE_DIR) / "lmm_test_bad_abi.so", d / "lmm_module_fake.so");
  ModuleRegistry with_fake({LMM_MODULE_DIR, d.path});
  e.clear();
  try {
    with_fake.select("fake", "--visibility");
  } catch (const InputError& err) {
    e = err.what();
  }
  REQUIRE_THAT(e, Contains("--visibility fake: ") &&
                      Contains("lmm_module_fake.so was found but "
                               "did not load") &&
                      Contains("ABI version 999") && Contains("usable modules: embree"));
}

TEST_CASE("modules: --visibility and --module-options with a method that has no light mesh",
          "[modules][cli][errors]") {
  TempDir d("vis_rt");
  small_scene(d);
  for (const char* opt : {"--visibility reference", "--module-options threads=1"}) {
    INFO(opt);
    std::string err;
    CHECK(run_lmm(fmt::format("render {} -o {} --method rt {}", (d / "scene.json").string(),
                              (d / "o.png").string(), opt),
                  &err) == 1);
    CHECK_THAT(err, Contains("applies to --method lmm only (this render's method is rt)"));
    CHECK_FALSE(fs::exists(d / "o.png"));
  }
}

TEST_CASE("modules: LMM_DISABLE_MODULES switches a module off", "[modules]") {
  // Appended to, never replaced: CI's leak-checking pass sets it to keep the
  // GPU modules off (their drivers leave allocations LeakSanitizer cannot
  // name when unloaded), and this test must not switch them back on.
  const char* env = std::getenv("LMM_DISABLE_MODULES");
  const std::string prior = env ? env : "";
  ::setenv("LMM_DISABLE_MODULES",
           (prior.empty() ? "" : prior + ",").append("reference,other").c_str(), 1);
  const std::vector<std::string> listed = disabled_modules_from_env();
  ModuleRegistry reg({LMM_MODULE_DIR});
  if (env)
    ::setenv("LMM_DISABLE_MODULES", prior.c_str(), 1);
  else
    ::unsetenv("LMM_DISABLE_MODULES");
  REQUIRE(std::count(listed.begin(), listed.end(), "reference") == 1);
  REQUIRE(std::count(listed.begin(), listed.end(), "other") == 1);
  const ModuleInfo* ref = nullptr;
  for (const ModuleInfo& m : reg.modules())
    if (m.name == "reference") ref = &m;
  REQUIRE(ref);
  REQUIRE(ref->disabled);
  REQUIRE_FALSE(ref->usable);
  for (const ModuleInfo& m : reg.modules())
    REQUIRE(m.disabled == (std::count(listed.begin(), listed.end(), m.name) == 1));
  REQUIRE_THROWS_WITH(reg.select("reference", "--visibility"),
                      Contains("disabled by LMM_DISABLE_MODULES"));
}

TEST_CASE("modules: a misspelt LMM_DISABLE_MODULES or a missing LMM_MODULE_PATH entry is said",
          "[modules][cli][errors]") {
  TempDir d("mod_typo");
  small_scene(d);
  // "embre" switches nothing off: the render goes on, and says so. The
  // environment's own list is kept (CI's leak pass keeps the GPU modules off).
  const char* env = std::getenv("LMM_DISABLE_MODULES");
  const std::string prior = env ? env : "";
  ::setenv("LMM_DISABLE_MODULES", (prior.empty() ? "" : prior + ",").append("embre").c_str(), 1);
  std::string err;
  const int rc = run_lmm(fmt::format("render {} -o {} --method lmm --h 0.5 --size 16x12 -q",
                                     (d / "scene.json").string(), (d / "o.png").string()),
                         &err);
  if (env)
    ::setenv("LMM_DISABLE_MODULES", prior.c_str(), 1);
  else
    ::unsetenv("LMM_DISABLE_MODULES");
  REQUIRE(rc == 0);
  CHECK_THAT(err, Contains("LMM_DISABLE_MODULES names embre, which no module found is called") &&
                      Contains("the modules found: embree"));
  // A name that a module has is not warned about.
  ModuleRegistry named({LMM_MODULE_DIR}, {"reference", "nosuch"});
  CHECK(named.unknown_disabled() == std::vector<std::string>{"nosuch"});
  // A search path entry that does not exist is a failure, and named where a
  // module is then not found.
  const fs::path gone = d / "no-such-folder";
  ModuleRegistry reg({gone, LMM_MODULE_DIR}, {});
  REQUIRE(reg.failures().size() >= 1);
  CHECK(reg.failures()[0].file == gone);
  // An empty name is no module's, not the first one without an alias.
  CHECK_THROWS_WITH(reg.select("", "--visibility"),
                    Contains("--visibility: no module named (the name is empty)"));
  CHECK_THROWS_WITH(reg.select("mymod", "--visibility"),
                    Contains("no such module") &&
                        Contains("the search path entry " + gone.string() + " does not exist"));
}

TEST_CASE("modules: a registry given its own disabled list uses it, not the environment",
          "[modules]") {
  // The environment's list is kept in the explicit one (see above), so the
  // GPU modules stay off where CI switched them off; only embree is probed.
  std::vector<std::string> off = disabled_modules_from_env();
  for (const char* n : {"reference", "vk-shadowvolume", "gl-shadowmap"}) off.push_back(n);
  ModuleRegistry reg({LMM_MODULE_DIR}, off);
  bool saw_embree = false;
  for (const ModuleInfo& m : reg.modules()) {
    const bool listed = std::count(off.begin(), off.end(), m.name) > 0;
    REQUIRE(m.disabled == listed);
    REQUIRE(m.probed);
    if (listed) REQUIRE_FALSE(m.usable);
    if (m.name == "embree") saw_embree = m.usable;
  }
  REQUIRE(saw_embree);
  REQUIRE_THROWS_WITH(reg.select("reference", "--visibility"), Contains("disabled"));
  // A module file selected by path is held to the same list.
  REQUIRE_THROWS_WITH(
      reg.select((fs::path(LMM_MODULE_DIR) / "lmm_module_reference.so").string(), "--visibility"),
      Contains("disabled"));
  REQUIRE(ModuleRegistry({LMM_MODULE_DIR}, {}).select("reference", "--visibility").name ==
          "reference");
}

TEST_CASE("modules: a bad file, a wrong ABI version and a missing symbol are clear errors",
          "[modules][errors]") {
  TempDir d("badmod");
  write_text(d / "garbage.so", "this is not an ELF file");
  REQUIRE_THAT(open_error(d / "garbage.so"), Contains("garbage.so") && Contains("cannot load"));
  REQUIRE_THAT(open_error(fs::path(LMM_FIXTURE_DIR) / "lmm_test_bad_abi.so"),
               Contains("ABI version 999") && Contains("version 1") && Contains("rebuild"));
  REQUIRE_THAT(open_error(fs::path(LMM_FIXTURE_DIR) / "lmm_test_no_symbol.so"),
               Contains("no symbol lmm_module_entry_v1"));
  // In a searched folder they are reported as not loaded, and the rest still load.
  fs::copy_file(fs::path(LMM_FIXTURE_DIR) / "lmm_test_bad_abi.so", d / "bad_abi.so");
  fs::copy_file(fs::path(LMM_MODULE_DIR) / "lmm_module_embree.so", d / "lmm_module_embree.so");
  ModuleRegistry reg({d.path});
  REQUIRE(reg.modules().size() == 1);
  REQUIRE(reg.failures().size() == 2);
}

TEST_CASE(
    "modules: a copy of backends/reference built against the installed package equals "
    "the embree module on an opaque scene",
    "[modules][package]") {
  TempDir d("oot");
  const fs::path so = build_copy_against_installed_lmm(d).so;

  Scene scene = small_scene(d);
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule embree(reg.select("embree", "test"), "");
  VisibilityModule reference(reg.select(so.string(), "test"), "");
  REQUIRE(reference.info().file == so);
  embree.set_scene(scene, 1e-5f);
  reference.set_scene(scene, 1e-5f);
  const std::vector<glm::vec3> pts = probe_points();
  size_t lit = 0, shadowed = 0;
  for (uint32_t l = 0; l < 2; ++l) {
    std::vector<float> a(pts.size()), b(pts.size());
    embree.query(l, pts.data(), pts.size(), a.data());
    reference.query(l, pts.data(), pts.size(), b.data());
    for (size_t i = 0; i < pts.size(); ++i) {
      INFO("light " << l << " point " << pts[i].x << "," << pts[i].y << "," << pts[i].z);
      REQUIRE(a[i] == b[i]);
      (a[i] == 1.0f ? lit : shadowed) += 1;
    }
  }
  // The scene must exercise both answers for the comparison to mean something.
  REQUIRE(lit > 500);
  REQUIRE(shadowed > 200);
}

TEST_CASE(
    "modules: the installed lmm renders with the copied reference module bit for bit as "
    "the tree's lmm with its own",
    "[modules][package]") {
  TempDir d("oot_render");
  const OutOfTreeModule oot = build_copy_against_installed_lmm(d);
  // small_scene's boxes and plate, and a glass pane over them: the module's
  // transparency (kt products) is compared too, not only opaque shadows.
  small_scene(d);  // writes scene.json and its meshes into d
  Json j = Json::parse(read_text(d / "scene.json"));
  write_box_obj(d / "pane.obj", {-2.5, 2.6, -2.5}, {0.5, 2.7, 0.5});
  j["objects"].push_back(
      {{"mesh", "pane.obj"}, {"material", {{"kd", 0.0}, {"kt", 0.6}, {"ior", 1.0}}}});
  write_text(d / "scene.json", j.dump());
  const std::string args = fmt::format(
      "render {} --size 40x30 --method lmm --h 0.25 --threads 2 -q", (d / "scene.json").string());
  // The README's third command, with the installed program...
  const std::string cmd =
      fmt::format("{} {} -o {} --visibility {} 2>{}", (oot.prefix / "bin/lmm").string(), args,
                  (d / "oot.exr").string(), oot.so.string(), (d / "oot.log").string());
  const int rc = std::system(cmd.c_str());
  INFO(cmd << "\n" << read_text(d / "oot.log"));
  REQUIRE(rc == 0);
  // ...and the tree's program with the tree's module, the answer it must equal.
  std::string err;
  const int tree_rc = run_lmm(
      fmt::format("{} -o {} --visibility reference", args, (d / "tree.exr").string()), &err);
  INFO(err);
  REQUIRE(tree_rc == 0);
  const Image a = read_image(d / "oot.exr"), b = read_image(d / "tree.exr");
  REQUIRE(a.width == 40);
  REQUIRE(a.height == 30);
  REQUIRE(b.width == a.width);
  REQUIRE(b.height == a.height);
  // Tolerance 0: the same C source in double precision, compiled without
  // contracted multiply-adds in both builds (C11 mode; -ffp-contract=off in
  // the tree), gives the same bits.
  size_t differ = 0;
  float lo = INFINITY, hi = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    differ += a.rgb[i] != b.rgb[i];
    lo = std::min(lo, a.rgb[i]);
    hi = std::max(hi, a.rgb[i]);
  }
  REQUIRE(differ == 0);
  // A picture with shadows in it, not a blank one that any module would match.
  REQUIRE(hi > 0.1f);
  REQUIRE(lo < 0.25f * hi);
}

TEST_CASE("modules: lmm modules lists every module and its probe", "[modules][cli]") {
  std::string err;
  TempDir d("list");
  fs::path out = d / "list.txt";
  int rc = std::system(fmt::format("{} modules > {} 2>&1", LMM_BINARY, out.string()).c_str());
  REQUIRE(rc == 0);
  std::string text = read_text(out);
  REQUIRE_THAT(text, Contains("embree") && Contains("reference") && Contains("Embree 3.13") &&
                         Contains("transparent-occluders"));
}

TEST_CASE("modules: the embree module's errors are safe from threads querying at once",
          "[modules][errors]") {
  // It declares LMM_CAP_THREAD_SAFE_QUERY, so failing queries on several
  // threads must each get a whole message (the message was once a shared
  // std::string that concurrent failures wrote to: 1 run in 3 of this test
  // then read 1198 whole messages of 1200).
  TempDir d("mod_threads");
  const Scene s = small_scene(d);
  ModuleRegistry reg({LMM_MODULE_DIR}, {});
  VisibilityModule m(reg.select("embree", "--visibility"), "");
  m.set_scene(s, 1e-4f);
  REQUIRE(m.thread_safe());
  const std::vector<glm::vec3> pts = probe_points();
  std::atomic<int> good{0}, bad{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::vector<float> out(pts.size());
      for (int i = 0; i < 300; ++i) {
        m.query(uint32_t(i % 2), pts.data(), pts.size(), out.data());
        good += std::all_of(out.begin(), out.end(), [](float v) { return v >= 0 && v <= 1; });
        try {
          m.query(uint32_t(7 + t), pts.data(), 3, out.data());
        } catch (const std::exception& e) {
          const std::string msg = e.what();
          bad += msg.find("does not exist (the scene has 2") != std::string::npos;
        }
      }
    });
  for (std::thread& th : threads) th.join();
  REQUIRE(good == 1200);
  REQUIRE(bad == 1200);
}

TEST_CASE("modules: lmm modules --json lists every module and every load failure",
          "[modules][cli]") {
  TempDir d("mod_json");
  // The environment's disabled list is kept (CI's leak pass switches the GPU
  // modules off there); a bad-ABI file on the path must show as a failure.
  const std::string cmd =
      fmt::format("LMM_MODULE_PATH={}/lmm_test_bad_abi.so {} modules --json > {}", LMM_FIXTURE_DIR,
                  LMM_BINARY, (d / "out.json").string());
  REQUIRE(std::system(cmd.c_str()) == 0);
  const Json j = Json::parse(read_text(d / "out.json"));
  const Json* embree = nullptr;
  for (const Json& m : j.at("modules"))
    if (m.at("name") == "embree") embree = &m;
  REQUIRE(embree);
  REQUIRE(embree->at("usable") == true);
  REQUIRE(embree->at("abi").at("version") == LMM_MODULE_ABI_VERSION);
  REQUIRE(embree->at("capabilities") ==
          Json({"transparent-occluders", "thread-safe", "blocker-distance"}));
  REQUIRE_THAT(embree->at("path").get<std::string>(), Contains("lmm_module_embree.so"));
  REQUIRE_THAT(embree->at("reason").get<std::string>(), Contains("Embree"));
  // Options as the module declares them (ABI 1.4).
  REQUIRE(embree->at("abi").at("minor") == 4);
  REQUIRE(embree->at("declares_options") == true);
  REQUIRE(embree->at("options").size() == 2);
  REQUIRE(embree->at("options")[0].at("name") == "threads");
  REQUIRE(embree->at("options")[0].at("default") == "0");
  REQUIRE(embree->at("options")[0].at("host_setting") == "threads");
  REQUIRE(embree->at("options")[1].at("name") == "own_bvh");
  REQUIRE(embree->at("options")[1].at("default") == "0");
  REQUIRE(j.at("failures").size() == 1);
  REQUIRE_THAT(j.at("failures")[0].at("reason").get<std::string>(), Contains("ABI version 999"));
  REQUIRE_THAT(j.at("search_path")[0].get<std::string>(), Contains("lmm_test_bad_abi.so"));
}

TEST_CASE("modules: an ABI 1.4 module's options, host setting and alias reach the host",
          "[modules][cli]") {
  const fs::path fixtures(LMM_FIXTURE_DIR);
  ModuleRegistry reg({LMM_MODULE_DIR, fixtures / "lmm_test_declares.so"}, {});
  const ModuleInfo embree = reg.select("embree", "--visibility");
  // A name wins over another module's alias ("declares" calls itself embree).
  REQUIRE(embree.file.filename() == "lmm_module_embree.so");
  REQUIRE(embree.abi_minor == 4);
  REQUIRE(embree.options.size() == 2);
  REQUIRE(embree.options[0].name == "threads");
  REQUIRE(embree.options[1].host_setting == LMM_HOST_SETTING_NONE);
  REQUIRE(embree.options[0].host_setting == LMM_HOST_SETTING_THREADS);
  // The host appends what the user did not give, and only that.
  CHECK(options_with_host_settings(embree, "", 3) == "threads=3");
  CHECK(options_with_host_settings(embree, "threads=1", 3) == "threads=1");
  const ModuleInfo dec = reg.select(fixtures / "lmm_test_declares.so", "--visibility");
  REQUIRE(dec.alias == "embree");
  REQUIRE(dec.options.size() == 2);
  CHECK(dec.options[1].name == "mode");
  CHECK(dec.options[1].default_value == "exact");
  CHECK(options_with_host_settings(dec, "mode=fast", 5) == "mode=fast,workers=5");
  CHECK(options_with_host_settings(dec, "workers=2,mode=fast", 5) == "workers=2,mode=fast");
  const ModuleInfo ref = reg.select("reference", "--visibility");
  REQUIRE(ref.declares_options);
  CHECK(ref.options.empty());
  CHECK(options_with_host_settings(ref, "", 3) == "");

  // In a render: the module's create() gets the host's --threads.
  TempDir d("declares");
  small_scene(d);
  std::string err;
  REQUIRE(run_lmm(fmt::format("render {} -o {} --size 16x12 --method lmm --h 0.5 --threads 2 -q "
                              "--visibility {} --module-options mode=fast --stats-json {}",
                              (d / "scene.json").string(), (d / "o.png").string(),
                              (fixtures / "lmm_test_declares.so").string(),
                              (d / "stats.json").string()),
                  &err) == 0);
  INFO(err);
  const Json st = Json::parse(read_text(d / "stats.json"));
  CHECK(st.at("lightmesh").at("module_stats").at("create_options") == "mode=fast,workers=2");

  // A table whose option name cannot be passed is refused, naming it.
  REQUIRE_THAT(open_error(fixtures / "lmm_test_bad_option.so"),
               Contains("options[0].name \"a=b\""));
}

TEST_CASE("modules: modules built from the ABI 1.0 and 1.2 headers load and render as today's",
          "[modules][cli]") {
  TempDir d("oldabi");
  small_scene(d);
  const std::string args = fmt::format(
      "render {} --size 40x30 --method lmm --h 0.25 --threads 2 -q", (d / "scene.json").string());
  std::string err;
  REQUIRE(run_lmm(fmt::format("{} -o {} --visibility reference", args, (d / "now.exr").string()),
                  &err) == 0);
  const Image now = read_image(d / "now.exr");
  for (const auto& [abi, minor] : {std::pair{"1_0", 0u}, std::pair{"1_2", 2u}}) {
    const fs::path so = fs::path(LMM_FIXTURE_DIR) / fmt::format("lmm_test_abi_{}.so", abi);
    INFO(so);
    const ModuleInfo m = open_module(so);
    CHECK(m.abi_minor == minor);
    CHECK(m.table->struct_size == (minor == 0 ? LMM_MODULE_SIZE_V1_0 : LMM_MODULE_SIZE_V1_2));
    CHECK_FALSE(m.declares_options);
    CHECK(m.alias.empty());
    CHECK(m.capabilities == (LMM_CAP_TRANSPARENT_OCCLUDERS | LMM_CAP_THREAD_SAFE_QUERY));
    // No option declared, none appended: an old module gets the user's string.
    CHECK(options_with_host_settings(m, "", 4) == "");
    const fs::path out = d / fmt::format("abi_{}.exr", abi);
    REQUIRE(run_lmm(fmt::format("{} -o {} --visibility {}", args, out.string(), so.string()),
                    &err) == 0);
    INFO(err);
    const Image img = read_image(out);
    REQUIRE(img.rgb.size() == now.rgb.size());
    // Tolerance 0: the same double-precision segment tests as today's module.
    CHECK(compare_images(img, now).max_abs == 0.0);
  }
  // Shadows in the picture, so that equality means something.
  float lo = INFINITY, hi = 0;
  for (float v : now.rgb) lo = std::min(lo, v), hi = std::max(hi, v);
  CHECK(hi > 0.1f);
  CHECK(lo < 0.25f * hi);
}

TEST_CASE("modules: a node's value does not depend on the nodes queried beside it",
          "[modules][determinism]") {
  // Twelve panes of different kt, tilted differently, between the points and
  // the light: a ray crosses several, and the product of their kt must not
  // depend on the order Embree's traversal met them in, which follows the
  // packet's other rays. (The fill sends nodes in a fixed order, but the
  // shade stage's lazy nodes go in batches made by thread timing.)
  TempDir d("packetmates");
  const Scene scene = panes_scene(d, {{0.4f, 9.0f, 0.3f}});
  ModuleRegistry reg({LMM_MODULE_DIR});
  for (const char* name : {"embree", "reference"}) {
    INFO("module " << name);
    VisibilityModule m(reg.select(name, "test"), "");
    m.set_scene(scene, 1e-5f);
    std::vector<glm::vec3> pts;
    for (int k = 0; k < 16; ++k)
      for (int i = 0; i < 16; ++i)
        pts.push_back({-2.4f + 0.31f * i, 0.2f + 0.013f * k, -2.3f + 0.29f * k});
    std::vector<float> batch(pts.size()), alone(pts.size()), reversed(pts.size());
    m.query(0, pts.data(), pts.size(), batch.data());
    for (size_t i = 0; i < pts.size(); ++i) m.query(0, &pts[i], 1, &alone[i]);
    std::vector<glm::vec3> rev(pts.rbegin(), pts.rend());
    m.query(0, rev.data(), rev.size(), reversed.data());
    // A ray through all twelve panes crosses each twice (its top and bottom).
    double all = 1.0;
    for (double kt : kPaneKt) all *= kt * kt;
    size_t differ = 0, through_all = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      differ += batch[i] != alone[i] || reversed[pts.size() - 1 - i] != alone[i];
      through_all += std::fabs(alone[i] / all - 1.0) < 1e-5;
    }
    INFO(differ << " of " << pts.size() << " points differ; " << through_all
                << " see the light through all twelve panes (product " << all << ")");
    REQUIRE(differ == 0);
    REQUIRE(through_all > 200);
  }
}

TEST_CASE("modules: the embree module over the host's rays gives its own BVH's values",
          "[modules][host-rays]") {
  // ABI 1.5: where the host offers its rays (its render BVH), the embree
  // module traces with them instead of building a BVH of its own. Values and
  // blocker distances must be those of its own BVH, bit for bit, through
  // transparent panes (kt products) and opaque boxes alike.
  TempDir d("hostrays");
  write_box_obj(d / "box.obj", {-1.0, 1.5, -1.0}, {0.2, 1.9, 0.4});
  const Scene scene = panes_scene(d, {{0.4f, 9.0f, 0.3f}, {-3.1f, 5.9f, -2.2f}},
                                  Json::array({{{"mesh", "box.obj"}}}));
  const EmbreeKernel kernel(kernel_objects(scene), 2);
  const HostRays host(kernel);
  ModuleRegistry reg({LMM_MODULE_DIR});
  VisibilityModule shared(reg.select("embree", "test"), "");
  VisibilityModule own(reg.select("embree", "test"), "own_bvh=1");
  shared.set_scene(scene, 1e-5f, nullptr, host.table());
  own.set_scene(scene, 1e-5f, nullptr, host.table());
  CHECK(shared.stats()["bvh"] == "host");
  CHECK(own.stats()["bvh"] == "own");
  std::vector<glm::vec3> pts;
  for (int k = 0; k < 16; ++k)
    for (int i = 0; i < 16; ++i)
      pts.push_back({-2.4f + 0.31f * i, 0.2f + 0.013f * k, -2.3f + 0.29f * k});
  for (uint32_t l = 0; l < 2; ++l) {
    INFO("light " << l);
    const size_t n = pts.size();
    std::vector<float> v[2], t[2];
    VisibilityModule* m[2] = {&shared, &own};
    for (int w = 0; w < 2; ++w) {
      v[w].resize(n), t[w].resize(n);
      m[w]->query_blockers(l, pts.data(), n, v[w].data(), t[w].data());
    }
    size_t differ = 0, partial = 0, blocked = 0;
    for (size_t i = 0; i < n; ++i) {
      differ += v[0][i] != v[1][i] || t[0][i] != t[1][i];
      partial += v[1][i] > 0.0f && v[1][i] < 1.0f;
      blocked += v[1][i] == 0.0f && t[1][i] < INFINITY;
    }
    INFO(differ << " of " << n << " differ; " << partial << " behind panes, " << blocked
                << " behind the box");
    REQUIRE(differ == 0);  // tolerance 0: the same rays
    REQUIRE(partial > 50);
    if (l == 1) REQUIRE(blocked > 10);
  }
}

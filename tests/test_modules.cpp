// The module contract as the host enforces it: discovery, selection, clear
// errors for bad files, and a module built out of tree against the header
// alone giving exactly the embree module's node visibility.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <thread>

#include "core/error.h"
#include "core/scene.h"
#include "pipeline/module_registry.h"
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

// A small opaque scene: a floor, two boxes and a tilted plate, two lights.
Scene small_scene(const TempDir& d) {
  write_quad_obj(d / "floor.obj", 6.0);
  write_box_obj(d / "a.obj", {-1.3, 0.0, -0.7}, {0.4, 1.1, 0.9});
  write_box_obj(d / "b.obj", {1.1, 0.3, -2.0}, {2.2, 2.4, -0.6});
  Json j{{"format", "whitted-scene-1"},
         {"camera",
          {{"eye", {0, 3, 8}},
           {"look_at", {0, 0, 0}},
           {"fov_y_deg", 45},
           {"width", 8},
           {"height", 8}}},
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

TEST_CASE("modules: out-of-tree reference module equals the embree module on an opaque scene",
          "[modules]") {
  TempDir d("oot");
  // Build backends/reference as a stranger would: its own project, the header only.
  const std::string cmd = fmt::format(
      "{0} -S {1}/backends/reference -B {2} -DCMAKE_BUILD_TYPE=Release >{2}.log 2>&1 && "
      "{0} --build {2} >>{2}.log 2>&1",
      LMM_CMAKE_COMMAND, LMM_SOURCE_DIR, (d / "build").string());
  INFO(read_text(d.path / "build.log"));
  REQUIRE(std::system(cmd.c_str()) == 0);
  const fs::path so = d / "build/lmm_module_reference.so";
  REQUIRE(fs::exists(so));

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
  REQUIRE(embree->at("capabilities") == Json({"transparent-occluders", "thread-safe"}));
  REQUIRE_THAT(embree->at("path").get<std::string>(), Contains("lmm_module_embree.so"));
  REQUIRE_THAT(embree->at("reason").get<std::string>(), Contains("Embree"));
  REQUIRE(j.at("failures").size() == 1);
  REQUIRE_THAT(j.at("failures")[0].at("reason").get<std::string>(), Contains("ABI version 999"));
  REQUIRE_THAT(j.at("search_path")[0].get<std::string>(), Contains("lmm_test_bad_abi.so"));
}

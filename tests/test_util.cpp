// Implementation of the shared test helpers (see test_util.h).
#include "tests/test_util.h"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <sstream>

namespace lmm::test {

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path = fs::temp_directory_path() /
         fmt::format("lmm-test-{}-{}-{}", tag, ::getpid(), counter.fetch_add(1));
  fs::remove_all(path);
  fs::create_directories(path);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path, ec);
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream f(file, std::ios::binary);
  f << text;
}

std::string read_text(const fs::path& file) {
  std::ifstream f(file, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_obj(const fs::path& file, const std::vector<glm::dvec3>& v,
               const std::vector<glm::u32vec3>& f) {
  std::string s;
  for (const auto& p : v) s += fmt::format("v {:.17g} {:.17g} {:.17g}\n", p.x, p.y, p.z);
  for (const auto& t : f) s += fmt::format("f {} {} {}\n", t.x + 1, t.y + 1, t.z + 1);
  write_text(file, s);
}

void write_box_obj(const fs::path& file, glm::dvec3 lo, glm::dvec3 hi) {
  std::vector<glm::dvec3> v;
  for (int i = 0; i < 8; ++i)
    v.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  // Faces as quads (CCW from outside), split into two triangles each.
  const unsigned q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                            {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  std::vector<glm::u32vec3> f;
  for (const auto& k : q) {
    f.push_back({k[0], k[1], k[2]});
    f.push_back({k[0], k[2], k[3]});
  }
  write_obj(file, v, f);
}

void write_quad_obj(const fs::path& file, double half, double y) {
  write_obj(file, {{-half, y, -half}, {-half, y, half}, {half, y, half}, {half, y, -half}},
            {{0, 1, 2}, {0, 2, 3}});
}

nlohmann::json minimal_scene() {
  return nlohmann::json{
      {"format", "whitted-scene-1"},
      {"camera",
       {{"eye", {0, 2, 5}},
        {"look_at", {0, 0, 0}},
        {"fov_y_deg", 45},
        {"width", 8},
        {"height", 6}}},
      {"lights", {{{"type", "point"}, {"position", {0, 5, 0}}, {"intensity", 1}}}},
      {"objects", {{{"mesh", "quad.obj"}}}}};
}

nlohmann::json twelve_panes(const fs::path& dir) {
  nlohmann::json objs = nlohmann::json::array();
  for (int i = 0; i < 12; ++i) {
    const std::string name = "pane" + std::to_string(i) + ".obj";
    write_box_obj(dir / name, {-3.0, 1.0 + 0.35 * i, -3.0}, {3.0, 1.05 + 0.35 * i, 3.0});
    objs.push_back(
        {{"mesh", name},
         {"material", {{"kd", 0.1}, {"kt", kPaneKt[i]}, {"ior", 1.0}}},
         {"transform", {{{"rotate_deg", {7.0 * (i % 4) - 9.0, 0, 5.0 * (i % 3) - 4.0}}}}}});
  }
  return objs;
}

int run_lmm(const std::string& args, std::string* err) {
  TempDir tmp("run");
  fs::path errfile = tmp / "stderr.txt";
  std::string cmd = fmt::format("{} {} >/dev/null 2>{}", LMM_BINARY, args, errfile.string());
  int status = std::system(cmd.c_str());
  if (err) *err = read_text(errfile);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace lmm::test

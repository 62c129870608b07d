// `lmm`: the command-line renderer. Subcommands:
//   lmm render SCENE.json -o OUT [--size WxH] [--threads N] [--method rt|lmm]
//              [--quiet] [--stats-json FILE]
// The spellings are a contract: other tools script them.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <regex>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "pipeline/render.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// SIGINT/SIGTERM: delete any temporary output in flight and leave at once.
// Nothing has been renamed into place unless it was complete.
extern "C" void on_signal(int sig) {
  lmm::remove_pending_temporaries();
  const char msg[] = "\nlmm: interrupted; no output file was written\n";
  ssize_t ignored = ::write(2, msg, sizeof msg - 1);
  (void)ignored;
  _exit(128 + sig);
}

struct RenderArgs {
  std::string scene, output, size, method, stats_json;
  int threads = 0;
  bool quiet = false;
};

void progress_bar(const char* stage, double f) {
  const int width = 30;
  int filled = int(f * width + 0.5);
  fmt::print(stderr, "\r{:<13} [{:<{}}] {:3.0f}%", stage, std::string(size_t(filled), '#'), width,
             f * 100.0);
  if (f >= 1.0) fmt::print(stderr, "\n");
  std::fflush(stderr);
}

int run_render(const RenderArgs& a) {
  const std::filesystem::path out(a.output);
  if (!lmm::is_supported_image_extension(out))
    throw lmm::InputError(fmt::format("-o {}: unsupported output format '{}'; use .png, .pfm or .exr",
                                      a.output, out.extension().string()));
  auto parent = out.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw lmm::InputError(fmt::format("-o {}: the directory {} does not exist", a.output, parent.string()));

  auto t0 = Clock::now();
  lmm::Scene scene = lmm::load_scene(a.scene);
  double load_s = seconds_since(t0);
  if (!a.size.empty()) {
    std::smatch m;
    if (!std::regex_match(a.size, m, std::regex(R"((\d{1,5})x(\d{1,5}))")) || std::stoi(m[1]) == 0 ||
        std::stoi(m[2]) == 0)
      throw lmm::InputError(fmt::format("--size {}: expected WIDTHxHEIGHT, e.g. 1024x768", a.size));
    scene.camera.width = std::stoi(m[1]);
    scene.camera.height = std::stoi(m[2]);
  }
  if (!a.method.empty()) scene.render.method = a.method;
  if (scene.render.method == "lmm")
    throw lmm::InputError(fmt::format(
        "{}: method \"lmm\" is not available in this build yet; render with --method rt",
        a.scene));
  if (!a.quiet && scene.dropped_degenerate)
    fmt::print(stderr, "load: dropped {} zero-area triangles\n", scene.dropped_degenerate);

  lmm::RenderOptions opt;
  opt.threads = a.threads;
  if (!a.quiet && ::isatty(2)) opt.progress = progress_bar;
  lmm::RenderResult r = lmm::render(scene, opt);
  r.stats.stages.insert(r.stats.stages.begin(), {"load", load_s});

  auto tw = Clock::now();
  lmm::write_image(r.image, out, scene.encoding);
  r.stats.add_stage("write", seconds_since(tw));
  if (!a.stats_json.empty()) {
    std::string text = r.stats.to_json().dump(2) + "\n";
    lmm::write_file_atomic(a.stats_json, [&](const std::filesystem::path& tmp) {
      std::ofstream f(tmp, std::ios::binary);
      f << text;
      if (!f.flush()) throw lmm::IoError(fmt::format("cannot write {}", a.stats_json));
    });
  }
  if (!a.quiet) {
    r.stats.print(stderr);
    fmt::print(stderr, "wrote {} ({}x{})\n", a.output, r.image.width, r.image.height);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  CLI::App app{
      "lmm: Whitted ray tracing with soft shadows from point lights by the Light Meshes Method.\n"
      "Scenes are JSON files in the whitted-scene-1 format (see docs/ and scenes/)."};
  app.require_subcommand(1);

  RenderArgs ra;
  CLI::App* render = app.add_subcommand("render", "Render a scene to an image (.png, .pfm or .exr)");
  render->add_option("scene", ra.scene, "Scene file (whitted-scene-1 JSON)")->required();
  render->add_option("-o,--output", ra.output, "Output image; the format follows the extension")
      ->required();
  render->add_option("--size", ra.size, "Image size WIDTHxHEIGHT (overrides the scene's camera)");
  render->add_option("--threads", ra.threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  render->add_option("--method", ra.method, "rt (one shadow ray per light) or lmm (light mesh)")
      ->check(CLI::IsMember({"rt", "lmm"}));
  render->add_flag("-q,--quiet", ra.quiet, "No progress bar and no statistics on stderr");
  render->add_option("--stats-json", ra.stats_json, "Also write the statistics as JSON to this file");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*render) return run_render(ra);
  } catch (const lmm::InputError& e) {
    fmt::print(stderr, "lmm: error: {}\n", e.what());
    return 1;
  } catch (const lmm::RenderCancelled&) {
    fmt::print(stderr, "lmm: cancelled\n");
    return 130;
  } catch (const std::exception& e) {
    fmt::print(stderr, "lmm: error: {}\n", e.what());
    return 1;
  }
  return 0;
}

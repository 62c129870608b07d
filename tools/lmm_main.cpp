// `lmm`: the command-line renderer. Subcommands:
//   lmm render SCENE.json|MODEL.glb (-o OUT | --print-scene FILE) [--size WxH] [--threads N]
//              [--method rt|lmm|area] [--quiet] [--stats-json FILE]
//              [--h H] [--r-over-h R] [--origin X,Y,Z] [--secondary true|false]
//              [--penumbra fixed|light] [--light-radius R] [--light-samples N]
//              [--aa N] [--aa-threshold T] [--visibility NAME] [--module-options K=V,..]
//              [--camera-depth NAME]
//              [--replay-fill] [--replay-shade] [--no-fill-streams] [--no-one-value]
//   lmm modules [--json]
//   lmm compare A B [--heatmap OUT.png] [--json]
//   lmm bench [--quick] [--scenes ..] [--sizes ..] [--h ..] [--r-over-h ..]
//             [--methods ..] [--repeat N] [--out DIR]   (tools/bench/)
// The spellings are a contract: other tools script them.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <regex>

#include "core/error.h"
#include "core/image.h"
#include "core/input_limits.h"
#include "core/metrics.h"
#include "core/scene.h"
#include "core/scene_from_model.h"
#include "pipeline/area_light.h"
#include "pipeline/module_registry.h"
#include "pipeline/render.h"
#include "tools/bench/bench_cli.h"
#include "tools/bench/replay.h"
#include "tools/cli_checks.h"
#include "tools/mpi/mpi_peers.h"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// What the signal handler says: true of `lmm render` (one output, renamed
// into place only when complete); `lmm bench` writes pictures as it goes.
const char* g_interrupted = "\nlmm: interrupted; no output file was written\n";

// SIGINT, SIGTERM, SIGHUP (terminal closed), SIGQUIT (Ctrl-\): delete any
// temporary output in flight and leave at once.
// Nothing has been renamed into place unless it was complete.
extern "C" void on_signal(int sig) {
  lmm::remove_pending_temporaries();
  ssize_t ignored = ::write(2, g_interrupted, std::strlen(g_interrupted));
  (void)ignored;
  _exit(128 + sig);
}

struct RenderArgs {
  std::string scene, output, size, method, stats_json, visibility, camera_depth, module_options;
  std::string print_scene, penumbra, secondary;
  std::optional<std::string> origin;  // given empty is an error, not absent
  std::optional<double> h, r_over_h, light_radius;
  std::optional<int> light_samples;
  std::optional<int> aa;
  std::optional<double> aa_threshold;
  int threads = 0;
  bool quiet = false;
  bool replay_shade = false;
  bool replay_fill = false;
  bool no_fill_streams = false;
  bool no_one_value = false;
};

struct CompareArgs {
  std::string a, b, heatmap;
  bool json = false;
};

// `lmm compare`: error metrics between two images (0-1 scale), optionally a
// heat map of the per-pixel error.
int run_compare(const CompareArgs& c) {
  const lmm::Image a = lmm::read_image(c.a), b = lmm::read_image(c.b);
  lmm::ImageErrors e;
  try {
    e = lmm::compare_images(a, b);
  } catch (const lmm::InputError& err) {
    throw lmm::InputError(fmt::format("{} and {}: {}", c.a, c.b, err.what()));
  }
  if (!c.heatmap.empty())
    lmm::write_image(lmm::error_heatmap(a, b), c.heatmap, lmm::Encoding::Linear);
  if (c.json) {
    nlohmann::json j{
        {"rmse", e.rmse}, {"max_abs", e.max_abs}, {"frac_over_1_255", e.frac_over_1_255}};
    // JSON has no infinity: identical images report psnr as null.
    j["psnr"] = std::isfinite(e.psnr) ? nlohmann::json(e.psnr) : nlohmann::json(nullptr);
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("rmse {:.6g}\npsnr {:.2f} dB\nmax_abs {:.6g}\nfrac_over_1_255 {:.6g}\n", e.rmse,
               e.psnr, e.max_abs, e.frac_over_1_255);
  }
  return 0;
}

// What the host fills in for an option, in words ("" for nothing).
std::string host_setting_name(uint32_t s) {
  return s == LMM_HOST_SETTING_THREADS ? "threads" : "";
}

// `lmm modules --json`: the same as one JSON object, for scripts.
int run_modules_json(const lmm::ModuleRegistry& reg) {
  nlohmann::json mods = nlohmann::json::array(), fails = nlohmann::json::array();
  for (const lmm::ModuleInfo& m : reg.modules()) {
    nlohmann::json options = nlohmann::json::array();
    for (const lmm::ModuleOption& o : m.options)
      options.push_back({{"name", o.name},
                         {"type", o.type},
                         {"default", o.default_value},
                         {"help", o.help},
                         {"host_setting", host_setting_name(o.host_setting)}});
    mods.push_back({{"name", m.name},
                    {"alias", m.alias},
                    {"version", m.version},
                    {"abi",
                     {{"version", m.table->abi_version},
                      {"minor", m.abi_minor},
                      {"table_bytes", m.table->struct_size}}},
                    {"declares_options", m.declares_options},
                    {"options", options},
                    {"usable", m.usable},
                    {"disabled", m.disabled},
                    {"reason", m.probe_message},
                    {"description", m.description},
                    {"capabilities", lmm::capability_list(m.capabilities)},
                    {"path", m.file.string()}});
  }
  for (const lmm::ModuleLoadFailure& f : reg.failures())
    fails.push_back({{"path", f.file.string()}, {"reason", f.reason}});
  nlohmann::json search = nlohmann::json::array();
  for (const auto& p : lmm::ModuleRegistry::default_search_path()) search.push_back(p.string());
  fmt::print("{}\n", nlohmann::json{{"search_path", search},
                                    {"modules", mods},
                                    {"failures", fails},
                                    {"unknown_disabled", reg.unknown_disabled()}}
                         .dump(2));
  return 0;
}

// `lmm modules`: every module found, with its probe result.
int run_modules(bool json) {
  lmm::ModuleRegistry reg(lmm::ModuleRegistry::default_search_path());
  if (json) return run_modules_json(reg);
  fmt::print("Search path (LMM_MODULE_PATH first):\n");
  for (const auto& p : lmm::ModuleRegistry::default_search_path()) fmt::print("  {}\n", p.string());
  fmt::print("\n{:<18} {:<8} {:<9} {:<36} {}\n", "module", "version", "usable", "capabilities",
             "probe");
  for (const lmm::ModuleInfo& m : reg.modules()) {
    fmt::print("{:<18} {:<8} {:<9} {:<36} {}\n  {}\n  {}\n", m.name, m.version,
               m.disabled ? "disabled" : (m.usable ? "yes" : "no"),
               lmm::capability_names(m.capabilities), m.probe_message, m.description,
               m.file.string());
    if (!m.alias.empty()) fmt::print("  alias: {}\n", m.alias);
    if (!m.declares_options)
      fmt::print("  options: not declared (an ABI 1.{} module; see its own documentation)\n",
                 m.abi_minor);
    else if (m.options.empty())
      fmt::print("  options: none\n");
    for (const lmm::ModuleOption& o : m.options) {
      const std::string host = host_setting_name(o.host_setting);
      fmt::print("  --module-options {}=<{}>  default {}{}: {}\n", o.name, o.type, o.default_value,
                 host.empty() ? "" : ", the host gives its --" + host, o.help);
    }
  }
  if (reg.modules().empty()) fmt::print("(no modules found)\n");
  for (const lmm::ModuleLoadFailure& f : reg.failures())
    fmt::print("\nnot loaded: {}\n  {}\n", f.file.string(), f.reason);
  const std::string w = lmm::unknown_disabled_warning(reg);
  if (!w.empty()) fmt::print(stderr, "lmm: warning: {}\n", w);
  return 0;
}

void progress_bar(const char* stage, double f) {
  const int width = 30;
  int filled = int(f * width + 0.5);
  fmt::print(stderr, "\r{:<15} [{:<{}}] {:3.0f}%", stage, std::string(size_t(filled), '#'), width,
             f * 100.0);
  if (f >= 1.0) fmt::print(stderr, "\n");
  std::fflush(stderr);
}

// --origin X,Y,Z: three finite coordinates within what the kernels trace, as
// the scene key render.lightmesh.origin must be.
glm::dvec3 parse_origin(const std::string& text) {
  std::vector<std::string> parts(1);
  for (char c : text) {
    if (c == ',')
      parts.emplace_back();
    else
      parts.back().push_back(c);
  }
  if (parts.size() != 3)
    throw lmm::InputError(fmt::format(
        "--origin {}: expected three numbers X,Y,Z (a light-mesh node's position), e.g. 0,0.5,0",
        text));
  glm::dvec3 p;
  for (int i = 0; i < 3; ++i) {
    const std::string& v = parts[size_t(i)];
    char* end = nullptr;
    p[i] = std::strtod(v.c_str(), &end);
    while (end && *end == ' ') ++end;
    if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(p[i]))
      throw lmm::InputError(
          fmt::format("--origin {}: '{}' is not a finite number; give X,Y,Z", text, v));
    if (std::fabs(p[i]) > lmm::kMaxCoordinate)
      throw lmm::InputError(
          fmt::format("--origin {}: {:g} is beyond the largest coordinate lmm traces (|x| <= {:g}, "
                      "docs/input-limits.md); move the grid closer to the scene's origin",
                      text, p[i], lmm::kMaxCoordinate));
  }
  return p;
}

// A scene file; one that does not parse and whose extension is not .json is
// most likely a model in a format this build does not read: said so.
lmm::Scene load_scene_file(const std::string& file) {
  std::string ext = std::filesystem::path(file).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  try {
    return lmm::load_scene(file);
  } catch (const lmm::InputError& e) {
    const std::string what = e.what();
    if (ext == ".json" || what.find("malformed JSON") == std::string::npos) throw;
    throw lmm::InputError(fmt::format(
        "{}\n  (read as a whitted-scene-1 JSON file: '{}' is not a model format this build "
        "reads, which are .gltf, .glb, .obj, .off, .ply and those this Assimp imports)",
        what, ext.empty() ? "(no extension)" : ext));
  }
}

// The settings every process of an MPI job must share, one per line (the
// scene itself is compared by check_same_scene; -o and --threads may differ).
std::string render_settings(const lmm::Scene& s, const lmm::RenderOptions& o) {
  const lmm::RenderSettings& r = s.render;
  std::string out = fmt::format(
      "--size={}x{}\n--method={}\n--light-samples={}\n--aa={}\n--aa-threshold={}\n--h={}\n"
      "--r-over-h={}\n--penumbra={}\n--secondary={}\n--visibility={}\n--camera-depth={}\n"
      "--module-options={}\n--no-fill-streams={}\n--no-one-value={}\n",
      s.camera.width, s.camera.height, r.method, r.light_samples, r.aa, r.aa_threshold,
      r.lightmesh.h ? fmt::format("{}", *r.lightmesh.h) : "(none)", r.lightmesh.r_over_h,
      r.lightmesh.penumbra, r.lightmesh.secondary, r.visibility, r.camera_depth, o.module_options,
      !o.fill_streams, !o.one_value);
  out += r.lightmesh.origin ? fmt::format("--origin={},{},{}\n", r.lightmesh.origin->x,
                                          r.lightmesh.origin->y, r.lightmesh.origin->z)
                            : "--origin=(none)\n";
  for (size_t l = 0; l < s.lights.size(); ++l)
    out += fmt::format("--light-radius (light {})={}\n", l, s.lights[l].radius);
  return out;
}

// An output that is one of the render's input files would destroy it.
void check_not_an_input(const std::string& option, const std::string& out, const lmm::Scene& s) {
  std::error_code ec;
  for (const std::filesystem::path& in : s.inputs)
    if (std::filesystem::equivalent(out, in, ec))
      throw lmm::InputError(fmt::format(
          "{} {}: that is an input of this render ({}); writing it would destroy it: choose "
          "another file",
          option, out, in.string()));
}

// Two outputs that are one file: the second would overwrite the first.
void check_distinct_outputs(const std::string& a_option, const std::string& a,
                            const std::string& b_option, const std::string& b) {
  std::error_code ec1, ec2;
  if (a.empty() || b.empty()) return;
  const auto ca = std::filesystem::weakly_canonical(a, ec1);
  const auto cb = std::filesystem::weakly_canonical(b, ec2);
  if (!ec1 && !ec2 && ca == cb)
    throw lmm::InputError(fmt::format("{} {} and {} {}: one file for two outputs; give two names",
                                      a_option, a, b_option, b));
}

// --size WIDTHxHEIGHT: {width, height}, each in 1..65536.
std::pair<int, int> parse_size(const std::string& size) {
  std::smatch m;
  if (!std::regex_match(size, m, std::regex(R"((\d+)x(\d+))")))
    throw lmm::InputError(fmt::format("--size {}: expected WIDTHxHEIGHT, e.g. 1024x768", size));
  // More than 9 digits is out of range whatever they say.
  const auto dim = [](const std::string& d) { return d.size() > 9 ? 1L << 40 : std::stol(d); };
  const long w = dim(m[1]), h = dim(m[2]);
  if (w < 1 || w > 65536 || h < 1 || h > 65536)
    throw lmm::InputError(
        fmt::format("--size {}: width and height must be in 1..65536 pixels each", size));
  return {int(w), int(h)};
}

// --print-scene writes what a scene file can hold; a setting given with it
// that has no key there is refused rather than dropped.
void check_print_scene_options(const RenderArgs& a) {
  std::vector<std::string> no_key;
  if (!a.stats_json.empty()) no_key.push_back("--stats-json");
  if (a.method == "area") no_key.push_back("--method area");
  if (a.light_samples) no_key.push_back("--light-samples");
  if (!a.module_options.empty()) no_key.push_back("--module-options");
  if (a.replay_fill) no_key.push_back("--replay-fill");
  if (a.replay_shade) no_key.push_back("--replay-shade");
  if (a.no_fill_streams) no_key.push_back("--no-fill-streams");
  if (a.no_one_value) no_key.push_back("--no-one-value");
  if (no_key.empty()) return;
  const bool one = no_key.size() == 1;
  throw lmm::InputError(fmt::format(
      "--print-scene {}: {} {} no key in a scene file, so the written scene cannot hold {}; "
      "leave {} out here and give {} when you render the written file",
      a.print_scene, fmt::join(no_key, ", "), one ? "has" : "have", one ? "it" : "them",
      one ? "it" : "them", one ? "it" : "them"));
}

// The command line's scene settings, written into a model's document under
// the keys the scene format gives them (docs/scenes-gltf.md).
void apply_render_args(const RenderArgs& a, nlohmann::ordered_json& doc) {
  if (!a.size.empty()) {
    const auto [w, h] = parse_size(a.size);
    doc["camera"]["width"] = w, doc["camera"]["height"] = h;
  }
  nlohmann::ordered_json& render = doc["render"];
  if (!a.method.empty()) render["method"] = a.method;
  if (!a.visibility.empty()) render["visibility"] = a.visibility;
  if (!a.camera_depth.empty()) render["camera_depth"] = a.camera_depth;
  if (a.aa) render["aa"] = *a.aa;
  if (a.aa_threshold) render["aa_threshold"] = *a.aa_threshold;
  nlohmann::ordered_json& lm = render["lightmesh"];
  if (a.h) lm["h"] = *a.h;
  if (a.r_over_h) lm["r_over_h"] = *a.r_over_h;
  if (a.origin) {
    const glm::dvec3 o = parse_origin(*a.origin);
    lm["origin"] = {o.x, o.y, o.z};
  }
  if (!a.secondary.empty()) lm["secondary"] = a.secondary == "true";
  if (!a.penumbra.empty()) lm["penumbra"] = a.penumbra;
  if (a.light_radius)
    for (nlohmann::ordered_json& l : doc["lights"]) l["radius"] = *a.light_radius;
}

// `lmm render MODEL --print-scene FILE`: the whitted-scene-1 document that
// `lmm render MODEL` renders with the same settings, naming the model
// relative to FILE's folder.
int write_model_scene(const RenderArgs& a) {
  if (!lmm::is_model_file(a.scene))
    throw lmm::InputError(fmt::format(
        "--print-scene {}: {} is not a model file (.gltf, .glb, .obj, ...); a scene file is "
        "already its own whitted-scene-1 document",
        a.print_scene, a.scene));
  check_print_scene_options(a);
  const std::filesystem::path dest(a.print_scene);
  lmm::check_output_file(dest);
  nlohmann::ordered_json doc;
  const lmm::Scene scene =
      lmm::load_model_scene(a.scene, &doc, dest.parent_path(),
                            [&](nlohmann::ordered_json& d) { apply_render_args(a, d); });
  check_not_an_input("--print-scene", a.print_scene, scene);
  for (const std::string& w : scene.warnings) fmt::print(stderr, "lmm: warning: {}\n", w);
  const std::string text = doc.dump(2) + "\n";
  lmm::write_file_atomic(dest, [&](const std::filesystem::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f.flush()) throw lmm::IoError(fmt::format("cannot write {}", a.print_scene));
  });
  if (!a.quiet) fmt::print(stderr, "wrote {}\n", a.print_scene);
  return 0;
}

// `peers`: this process is one of an MPI job's (tools/mpi/): it renders its
// share; process 0 alone checks and writes the outputs and prints.
int run_render(const RenderArgs& a, lmm::Peers* peers) {
  const bool lead = !peers || peers->rank() == 0;
  if (!a.print_scene.empty()) {
    if (!a.output.empty())
      throw lmm::InputError(fmt::format(
          "-o {} and --print-scene {}: give one; --print-scene writes the scene and renders "
          "nothing",
          a.output, a.print_scene));
    return write_model_scene(a);
  }
  if (a.output.empty())
    throw lmm::InputError("render: -o OUT is required (or --print-scene FILE for a model)");
  const std::filesystem::path out(a.output);
  if (!lmm::is_supported_image_extension(out))
    throw lmm::InputError(
        fmt::format("-o {}: unsupported output format '{}'; use .png, .pfm or .exr", a.output,
                    out.extension().string()));
  auto parent = out.parent_path();
  if (lead && !parent.empty() && !std::filesystem::is_directory(parent))
    throw lmm::InputError(
        fmt::format("-o {}: the directory {} does not exist", a.output, parent.string()));

  // Every output is checked before the render, not found unwritable after it.
  check_distinct_outputs("-o", a.output, "--stats-json", a.stats_json);
  if (lead) lmm::check_output_file(out);
  if (lead && !a.stats_json.empty()) lmm::check_output_file(a.stats_json);

  auto t0 = Clock::now();
  lmm::Scene scene =
      lmm::is_model_file(a.scene) ? lmm::load_model_scene(a.scene) : load_scene_file(a.scene);
  double load_s = seconds_since(t0);
  // Said even with --quiet: they are about the picture, not the statistics.
  if (lead)
    for (const std::string& w : scene.warnings) fmt::print(stderr, "lmm: warning: {}\n", w);
  if (peers) lmm::check_same_scene(*peers, scene);
  check_not_an_input("-o", a.output, scene);
  if (!a.stats_json.empty()) check_not_an_input("--stats-json", a.stats_json, scene);
  if (!a.size.empty()) std::tie(scene.camera.width, scene.camera.height) = parse_size(a.size);
  if (!a.method.empty()) scene.render.method = a.method;
  if (!a.penumbra.empty()) scene.render.lightmesh.penumbra = a.penumbra;
  const bool sized = scene.render.method == "lmm" && scene.render.lightmesh.penumbra == "light";
  if (a.light_radius && scene.render.method != "area" && !sized)
    throw lmm::InputError(fmt::format(
        "--light-radius applies to --method area and to --penumbra light only (this render's "
        "method is {}, penumbra {}); add --method area or --penumbra light",
        scene.render.method, scene.render.lightmesh.penumbra));
  if (a.light_samples && scene.render.method != "area")
    throw lmm::InputError(fmt::format(
        "--light-samples applies to --method area only (this render's method is {}); add "
        "--method area",
        scene.render.method));
  // The visibility module fills light meshes: other methods have none.
  if ((!a.visibility.empty() || !a.module_options.empty()) && scene.render.method != "lmm")
    throw lmm::InputError(fmt::format(
        "{} applies to --method lmm only (this render's method is {}); add --method lmm, or "
        "leave it out",
        a.visibility.empty() ? "--module-options" : "--visibility", scene.render.method));
  // The fixed-radius light mesh's switches: other methods, and --penumbra
  // light, have neither its stream calls nor its one-value rule.
  if ((a.no_fill_streams || a.no_one_value) && (scene.render.method != "lmm" || sized))
    throw lmm::InputError(fmt::format(
        "{} applies to --method lmm with --penumbra fixed only (this render's method is {}, "
        "penumbra {}); leave it out",
        a.no_fill_streams ? "--no-fill-streams" : "--no-one-value", scene.render.method,
        scene.render.lightmesh.penumbra));
  if (a.light_radius)
    for (lmm::PointLight& l : scene.lights) l.radius = float(*a.light_radius);
  if (a.light_samples) scene.render.light_samples = *a.light_samples;
  if (a.aa) scene.render.aa = *a.aa;
  if (a.aa_threshold) scene.render.aa_threshold = *a.aa_threshold;
  if (a.h) scene.render.lightmesh.h = *a.h;
  if (a.r_over_h) scene.render.lightmesh.r_over_h = *a.r_over_h;
  if (a.origin) scene.render.lightmesh.origin = parse_origin(*a.origin);
  if (!a.secondary.empty()) scene.render.lightmesh.secondary = a.secondary == "true";
  if (!a.visibility.empty()) scene.render.visibility = a.visibility;
  if (!a.camera_depth.empty()) scene.render.camera_depth = a.camera_depth;
  if (lead && !a.quiet && scene.dropped_degenerate)
    fmt::print(stderr, "load: dropped {} zero-area triangles\n", scene.dropped_degenerate);

  lmm::RenderOptions opt;
  opt.threads = a.threads;
  opt.module_options = a.module_options;
  if (a.visibility.empty()) opt.visibility_from = scene.file.string() + ": render.visibility";
  opt.h_from = a.h ? "--h" : scene.file.string() + ": render.lightmesh.h";
  opt.origin_from = a.origin ? "--origin" : scene.file.string() + ": render.lightmesh.origin";
  if (a.camera_depth.empty()) opt.camera_depth_from = scene.file.string() + ": render.camera_depth";
  if ((a.replay_fill || a.replay_shade) && peers && peers->size() > 1)
    throw lmm::InputError(fmt::format(
        "--replay-fill and --replay-shade time one process's stages: run them without mpirun "
        "(this job has {} processes)",
        peers->size()));
  opt.after_render = lmm::bench::replay_stages(a.replay_fill, a.replay_shade);
  opt.fill_streams = !a.no_fill_streams;
  opt.one_value = !a.no_one_value;
  if (peers) lmm::check_same_settings(*peers, render_settings(scene, opt));
  if (!a.quiet && ::isatty(2) && !peers) opt.progress = progress_bar;
  // Said even with --quiet, as the scene's warnings are.
  if (lead) opt.warn = [](const std::string& w) { fmt::print(stderr, "lmm: warning: {}\n", w); };
  opt.peers = peers;
  lmm::RenderResult r = lmm::render(scene, opt);
  if (!lead) return 0;  // process 0 has the image
  r.stats.stages.insert(r.stats.stages.begin(), {"load", load_s});

  // A pixel that overflowed is an answer no output format can hold.
  size_t bad = 0, first = 0;
  for (size_t i = r.image.rgb.size(); i-- > 0;)
    if (!std::isfinite(r.image.rgb[i])) ++bad, first = i;
  if (bad)
    throw lmm::InputError(fmt::format(
        "{}: not written: {} pixel values are not finite ({}, the first at pixel ({}, {})); the "
        "scene's values overflow float: lower ks or kt (below 1 each), max_depth or the colours",
        a.output, bad, std::isnan(r.image.rgb[first]) ? "NaN" : "infinite",
        first / 3 % size_t(r.image.width), first / 3 / size_t(r.image.width)));

  auto tw = Clock::now();
  lmm::write_image(r.image, out, scene.encoding);
  r.stats.add_stage("write", seconds_since(tw));
  if (!a.stats_json.empty()) {
    std::string text = r.stats.to_json().dump(2) + "\n";
    try {
      lmm::write_file_atomic(a.stats_json, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        if (!f.flush()) throw lmm::IoError(fmt::format("cannot write {}", a.stats_json));
      });
    } catch (...) {
      // One failed command leaves no half of its outputs behind.
      std::error_code ignored;
      std::filesystem::remove(out, ignored);
      throw;
    }
  }
  if (!a.quiet) {
    r.stats.print(stderr);
    fmt::print(stderr, "wrote {} ({}x{})\n", a.output, r.image.width, r.image.height);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(sig, on_signal);
  // Under mpirun/srun with several processes (before anything else: MPI
  // may take its own arguments); null when alone.
  std::unique_ptr<lmm::Peers> peers = lmm::start_peers(&argc, &argv);

  CLI::App app{
      "lmm: Whitted ray tracing with soft shadows from point lights by the Light Meshes Method.\n"
      "Scenes are JSON files in the whitted-scene-1 format (see docs/ and scenes/)."};
  app.require_subcommand(1);

  RenderArgs ra;
  CLI::App* render =
      app.add_subcommand("render", "Render a scene to an image (.png, .pfm or .exr)");
  render
      ->add_option("scene", ra.scene,
                   "Scene file (whitted-scene-1 JSON), or a model: .gltf, .glb, .obj, .off, "
                   ".ply or another format Assimp reads (docs/scenes-gltf.md)")
      ->required();
  render->add_option("-o,--output", ra.output, "Output image; the format follows the extension")
      ->check(lmm::non_empty("give a file name"));
  render
      ->add_option("--print-scene", ra.print_scene,
                   "Model files: write the equivalent whitted-scene-1 JSON to this file (to "
                   "edit and render later) instead of rendering; the scene settings given "
                   "with it (--size, --method, --h, ...) are written into it")
      ->check(lmm::non_empty("give a file name, or leave the option out"));
  render->add_option("--size", ra.size, "Image size WIDTHxHEIGHT (overrides the scene's camera)")
      ->check(lmm::non_empty("give WIDTHxHEIGHT, or leave the option out"));
  render->add_option("--threads", ra.threads, "Worker threads (default: all cores)")
      ->check(lmm::kThreadCount);
  render
      ->add_option("--method", ra.method,
                   "rt (one shadow ray per light), lmm (light mesh) or area (each light a "
                   "sphere of its radius, sampled by shadow rays)")
      ->check(CLI::IsMember({"rt", "lmm", "area"}));
  render->add_flag("-q,--quiet", ra.quiet, "No progress bar and no statistics on stderr");
  render
      ->add_option("--stats-json", ra.stats_json, "Also write the statistics as JSON to this file")
      ->check(lmm::non_empty("give a file name, or leave the option out"));
  render->add_option("--h", ra.h, "lmm: light-mesh grid step in scene units (render.lightmesh.h)")
      ->check(lmm::kPositiveNumber);
  render->add_option("--r-over-h", ra.r_over_h, "lmm: interpolation radius over h (default 2.1)")
      ->check(lmm::kPositiveNumber);
  render->add_option("--origin", ra.origin,
                     "lmm: a light-mesh node's position X,Y,Z; the grid is the lattice of step "
                     "h through it (render.lightmesh.origin; default: chosen by the renderer)");
  render
      ->add_option("--secondary", ra.secondary,
                   "lmm: true (the default) or false: whether reflection and refraction hits "
                   "use the light mesh too, or a shadow ray (render.lightmesh.secondary)")
      ->check(CLI::IsMember({"true", "false"}));
  render
      ->add_option("--penumbra", ra.penumbra,
                   "lmm: fixed (one radius r = r_over_h * h, the paper's method; default) or "
                   "light (each point's radius from the light's radius and the blockers' "
                   "distance; render.lightmesh.penumbra)")
      ->check(CLI::IsMember({"fixed", "light"}));
  render
      ->add_option("--light-radius", ra.light_radius,
                   "area and --penumbra light: every light's radius in scene units "
                   "(default: the scene's lights[].radius)")
      ->check(lmm::kNonNegativeNumber);
  render
      ->add_option("--light-samples", ra.light_samples,
                   fmt::format("area: shadow rays per light and shading point, 1 to {} "
                               "(default 64; 1 samples the light's centre)",
                               lmm::kMaxLightSamples))
      ->check(lmm::whole_number_in(1, lmm::kMaxLightSamples));
  render
      ->add_option("--aa", ra.aa,
                   fmt::format("Anti-aliasing: up to N x N sub-samples in pixels that differ from "
                               "a neighbour by more than --aa-threshold, 1 (off, the default) to "
                               "{} (render.aa)",
                               lmm::kMaxAa))
      ->check(lmm::whole_number_in(1, lmm::kMaxAa));
  render
      ->add_option("--aa-threshold", ra.aa_threshold,
                   fmt::format("Anti-aliasing: the difference (largest channel, 0-1 scale) that "
                               "makes a pixel supersampled; 0 = every pixel (default {:g}, "
                               "render.aa_threshold)",
                               lmm::kDefaultAaThreshold))
      ->check(lmm::number_in(0.0, 1.0));
  render
      ->add_option("--visibility", ra.visibility,
                   "lmm: module that fills node visibility (name or alias from `lmm modules`, "
                   "or a .so path)")
      ->check(lmm::non_empty(
          "give a module's name (lmm modules) or a .so path, or leave the option out"));
  render->add_option("--module-options", ra.module_options,
                     "lmm: options for the visibility module, key=value,key=value (`lmm "
                     "modules` lists each module's keys and defaults)");
  render
      ->add_option("--camera-depth", ra.camera_depth,
                   "Back end of the camera.depth stage: embree (the host's primary rays), or "
                   "the name, alias or .so path of a module with the camera-depth capability "
                   "(gl: the gl-shadowmap module's OpenGL visibility buffer)")
      ->check(
          lmm::non_empty("give embree, or a module's name or .so path, or leave the option out"));
  render->add_flag(
      "--replay-shade", ra.replay_shade,
      "Benchmarks: replay the shade stage's Embree queries alone afterwards and report "
      "both times (statistics: shade_replay)");
  render->add_flag("--replay-fill", ra.replay_fill,
                   "Benchmarks: the same for the lightmesh.fill stage's segment rays "
                   "(statistics: fill_replay)");
  render->add_flag("--no-fill-streams", ra.no_fill_streams,
                   "Benchmarks: lmm's fill stage traces every segment test in 16-wide packets "
                   "(no stream calls): the same image, for comparing costs");
  render->add_flag("--no-one-value", ra.no_one_value,
                   "Benchmarks: lmm builds every interpolation set in full (no one-value "
                   "rule): the same image, for comparing costs");

  CompareArgs ca;
  CLI::App* compare = app.add_subcommand(
      "compare", "Error metrics between two images (.png, .pfm, .exr), on the 0-1 scale");
  compare->add_option("a", ca.a, "First image")->required();
  compare->add_option("b", ca.b, "Second image")->required();
  compare
      ->add_option("--heatmap", ca.heatmap,
                   "Write the per-pixel error (largest channel) as a picture: black to white")
      ->check(lmm::non_empty("give a file name, or leave the option out"));
  compare->add_flag("--json", ca.json,
                    "Print one JSON object: rmse, psnr, max_abs, frac_over_1_255");

  CLI::App* modules = app.add_subcommand(
      "modules", "List the visibility modules found and whether they can run here");
  bool modules_json = false;
  modules->add_flag("--json", modules_json,
                    "One JSON object: search_path, modules (name, alias, version, abi, usable, "
                    "disabled, reason, description, capabilities, declares_options, options, "
                    "path) and failures (path, reason)");

  lmm::bench::Options bo;
  CLI::App* bench = lmm::bench::add_subcommand(app, bo);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // A process of an MPI job whose command line does not parse stops the
    // whole job: the others would wait for it in their first collective.
    if (peers && code != 0) {
      fmt::print(stderr, "lmm: error (rank {} of {}, host {}): the command line does not parse\n",
                 peers->rank(), peers->size(), peers->host());
      peers->abort_job(code);
    }
    return code;
  }
  // A failing process of an MPI job says why, naming itself, and stops the
  // whole job (the others may wait for it); no output is left behind.
  auto fail = [&](const char* what, int code) {
    if (peers) {
      fmt::print(stderr, "lmm: error (rank {} of {}, host {}): {}\n", peers->rank(), peers->size(),
                 peers->host(), what);
      lmm::remove_pending_temporaries();
      peers->abort_job(code);
    }
    fmt::print(stderr, "lmm: error: {}\n", what);
    return code;
  };
  try {
    if (!peers && lmm::announced_processes() > 1 && (*render || *bench))
      throw lmm::InputError(fmt::format(
          "started as one of {} MPI processes, but this lmm was built without MPI (install "
          "libopenmpi-dev and rebuild: docs/mpi.md), so each would do the whole job; run it "
          "alone",
          lmm::announced_processes()));
    if (*render) return run_render(ra, peers.get());
    if (*modules) return run_modules(modules_json);
    if (*compare) return run_compare(ca);
    if (*bench) {
      g_interrupted =
          "\nlmm: interrupted; no file was left half-written, but the report is not: --out "
          "holds only the pictures made so far\n";
      bo.peers = peers.get();  // under mpirun the ranks share the cells (bench_mpi.h)
      return lmm::bench::run_subcommand(*bench, bo, argc, argv);
    }
  } catch (const lmm::InputError& e) {
    return fail(e.what(), 1);
  } catch (const lmm::RenderCancelled&) {
    if (peers) return fail("cancelled", 130);
    fmt::print(stderr, "lmm: cancelled\n");
    return 130;
  } catch (const std::exception& e) {
    return fail(e.what(), 1);
  }
  return 0;
}

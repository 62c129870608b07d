// `lmm bench` (issue 6): the paper's experiment on our scenes. Renders a matrix
// of scene x size x h x r/h with RT and with LMM under every usable visibility
// module, in-process (pipeline render(), so RenderStats come directly), and
// measures each run against three references:
//   LMM with the `embree` module  the back end's fidelity (image metrics and
//                                 node-visibility disagreement)
//   RT                            the method's deviation (image metrics and
//                                 the leak, core/metrics_leak.h)
//   area:N (--reference)          the distance from the soft shadows of lights
//                                 of the scenes' radii: method area with many
//                                 samples, cached on disk (reference.cpp)
// Rows area:4, area:16, area:64 (method area) are the obvious alternative to
// LMM; each LMM row also gets an area run of the same cost (equal time).
// Outputs under --out: bench.csv, results.md (the paper's table layout with
// the paper's seconds beside ours), speed_vs_error.png (gnuplot), index.html
// with images and heat maps. See docs/benchmarks.md for every column.
#pragma once
#include <cstddef>
#include <filesystem>
#include <glm/vec3.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/metrics.h"
#include "core/metrics_leak.h"
#include "core/scene.h"
#include "pipeline/module_registry.h"
#include "pipeline/stats.h"

namespace lmm {
class Peers;  // pipeline/peers.h
}

namespace lmm::bench {

// Chosen from measured convergence curves (docs/benchmarks.md, "The area
// reference"): the smallest RMSE the bench reports is area:64's, and 4096
// samples are the fewest that differ from 4x as many by under a tenth of it
// on every bench scene (garden's foliage converges slowest, as N^-0.6).
inline constexpr int kDefaultReferenceSamples = 4096;

struct Options {
  std::filesystem::path
      scenes_dir;  // empty: ./scenes if it has gazebo.json, else the source tree's
  std::filesystem::path out = "bench-out";
  std::vector<std::string> scenes{"gazebo", "park", "garden"};
  std::vector<int> sizes{1024, 2048};
  std::vector<double> h{2.0, 1.0};  // the paper's row order
  std::vector<double> r_over_h{2.1, 3.1};
  std::vector<std::string> methods;  // empty: rt, lmm+embree, lmm+<every other usable module>,
                                     // area:4, area:16, area:64
  std::string reference;             // --reference area:N as given
  int reference_samples = kDefaultReferenceSamples;  // its N
  std::filesystem::path cache_dir;  // empty: $LMM_CACHE_DIR, ... (reference.cpp's cache_dir)
  bool no_cache = false;            // render the references even when cached
  bool equal_time = true;           // an area run at each LMM row's cost
  bool check_reference = false;     // also render area:4N and report the reference's error
  int repeat = 1;
  // Each repetition of a row other than rt renders rt just before it, so that
  // the row's time / RT is a ratio of two times taken a moment apart (the
  // host's speed moves by a quarter between rows; false: --no-rt-beside).
  bool rt_beside = true;
  int threads = 0;                   // 0: all cores
  double heat_scale = 32.0 / 255.0;  // error shown white in the heat maps
  int thumb = 512;                   // longest side of the pictures in the report; 0: full size
  int node_samples = 64;             // pixels per side sampled for node-visibility disagreement
  int aa = 1;                        // --aa: sub-samples per pixel side (1: one at the centre)
  double aa_threshold = kDefaultAaThreshold;
  bool quick = false;
  std::string command_line;  // for the report
  Peers* peers = nullptr;    // one of an MPI job's processes (bench_mpi.h); null: alone
};

// A method: "rt", "lmm+<module>" or "area:<samples>".
struct Method {
  std::string name;    // "rt" or "lmm+embree", ...
  std::string module;  // empty for rt and area
  ModuleInfo info;     // the module (lmm only)
  int samples = 0;     // area: light samples; 0 otherwise
  bool light = false;  // lmm with --penumbra light ("lmm+MODULE:light")
};
// "area:N" -> N, throwing InputError naming `what` for anything else.
int parse_area_method(const std::string& spec, const std::string& what);

struct MethodPlan {
  std::vector<Method> methods;     // rt first, lmm+embree second
  std::vector<std::string> notes;  // modules skipped and why
};

// The methods to run: --methods as given (an unusable module is an InputError
// naming its probe result), or by default rt, lmm+embree and every other
// usable module but `reference` (brute force: too slow for this matrix).
// rt and lmm+embree are always run (the references), first and second.
MethodPlan plan_methods(const Options& o, const ModuleRegistry& reg);

struct NodeDisagreement {
  size_t samples = 0;  // (node, light) pairs compared
  size_t differ = 0;   // of which |module - embree| > 1/255
  double share() const { return samples ? double(differ) / double(samples) : 0.0; }
};

struct Run {
  std::string scene;
  int size = 0;
  double h = 0, r_over_h = 0;  // 0 for rt
  std::string method, module;
  int samples = 0;                  // area runs: light samples
  std::string equal_time_of;        // an area run sized to cost the same as this lmm row's method
  std::vector<double> total_s;      // per repetition: sum of the render's stages
  std::vector<double> render_s;     // per repetition: first ray to last pixel
  std::vector<double> rt_beside_s;  // per repetition: rt's total_s just before it (rt_beside)
  std::vector<std::pair<std::string, std::vector<double>>> stages;  // per repetition
  RenderStats stats;  // of the first repetition (rays, light-mesh counters)
  // lmm runs, per repetition: the fill and shade stages' Embree queries
  // replayed alone (s), and each stage's time over its own repetition's
  // replay (a ratio of two times taken a moment apart, so a change of the
  // host's speed between repetitions does not skew it).
  std::vector<double> fill_embree_s, shade_embree_s, fill_ratio, shade_ratio;
  size_t peak_rss = 0;  // bytes, largest over the repetitions (VmHWM, reset before each)
  std::optional<ImageErrors> vs_embree, vs_rt, vs_area;
  std::optional<NodeDisagreement> nodes;
  std::optional<LeakResult> leak;     // image space: r projected at the pixel's depth
  std::optional<LeakResult> leak_3d;  // scene space: r between hit points
  // Pictures, relative to --out (empty when not written).
  std::string image, heat_rt, heat_embree, leak_map;

  double median_total() const;
  double min_total() const;
  double max_total() const;
  double median_stage(const std::string& name) const;  // -1 when absent
  // The median over the repetitions of total_s / rt_beside_s (-1 without
  // rt_beside_s); over_rt(rt_row) falls back to the rt row's median.
  double median_over_rt_beside() const;
  double over_rt(const Run* rt_row) const;
};

double median(std::vector<double> v);

// Where the paper's seconds are (shared/paper.md §5).
struct PaperRow {
  const char* scene;  // ours: gazebo, park, garden
  int size;
  double h, r_over_h;
  double lmm, sm, sv;
};
const std::vector<PaperRow>& paper_rows();
const PaperRow* paper_row(const std::string& scene, int size, double h, double r_over_h);
// Paper column for one of our modules: "LMM" (embree), "LMM-SM" (gl-shadowmap),
// "LMM-SV" (vk-shadowvolume), or "" when the paper has none.
std::string paper_column(const std::string& module);

// RT's shadow edges for one scene and size, for the leak (see metrics_leak.h).
struct RtShadows {
  int width = 0, height = 0;
  std::vector<float> edge_distance;  // pixels to the nearest RT shadow-edge pixel
  std::vector<float> depth;          // along the camera axis; < 0: outside the leak's domain
  std::vector<glm::vec3> points;     // primary-hit points (the 3D leak)
  std::vector<uint8_t> edge, domain;
  double focal_px = 0;  // (height / 2) / tan(fov_y / 2)
  size_t edge_pixels = 0;
};
RtShadows rt_shadows(const Scene& scene, int threads);
// r projected at each pixel's depth: r * focal / depth (-1 outside the domain).
std::vector<float> radius_px(const RtShadows& s, double r);

// Node-visibility disagreement of `candidate` against the embree module over
// the candidate nodes (rule (2) without the segment test) of a sample of
// pixels: see docs/benchmarks.md.
NodeDisagreement node_disagreement(const Scene& scene, const ModuleInfo& candidate,
                                   const ModuleInfo& embree, double h, double r_over_h, int threads,
                                   int sample_side);

std::string machine_description();

// The area-light reference of one scene at its camera's size (reference.cpp):
// method area with `samples` samples, read from the cache when a render of
// the same scene content, size, light radii and samples is there.
struct Reference {
  Image image;
  std::filesystem::path file;  // the cache entry
  bool from_cache = false;
  double seconds = 0;  // the render's time when made here
};
// The references folder made and a file written in it, before any render:
// InputError naming where the cache folder came from (--cache-dir or the
// variable) where it cannot be.
void check_cache_dir(const Options& o);
// A digest of everything a render of method area depends on.
std::string reference_key(const Scene& scene, int samples);
Reference area_reference(const Scene& scene, const std::string& scene_name, int samples,
                         const Options& o);
// Its pieces, for a reference rendered by another MPI rank (bench_mpi.h): the
// cache entry's path; the entry when it is there, whole and of the scene's
// size (never with --no-cache); the render (its time in *seconds); the write.
std::filesystem::path reference_file(const Scene& scene, const std::string& scene_name, int samples,
                                     const Options& o);
std::optional<Image> cached_reference(const Scene& scene, const std::filesystem::path& file,
                                      const Options& o);
Image render_reference(const Scene& scene, int samples, int threads, double* seconds);
void store_reference(const Image& img, const std::filesystem::path& file, const Options& o);

// Reports (report_*.cpp). Writers throw IoError when a file cannot be
// written; write_plot returns false when gnuplot did not make the PNG (its
// output is in plot.log).
struct Report {
  const Options& opt;
  const MethodPlan& plan;
  const std::vector<Run>& runs;
  std::string machine;
  std::vector<std::string> notes;
};
void write_csv(const Report& r, const std::filesystem::path& file);
// The tables of the report, shared by results.md and index.html.
struct Table {
  std::string title, caption;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
std::vector<Table> result_tables(const Report& r);
// Errors against the area reference, and the equal-time comparison (report_area.cpp).
std::vector<Table> area_tables(const Report& r);
std::string to_markdown(const Table& t);
std::string to_html(const Table& t);
std::string html_escape(const std::string& s);
// Writes text to file atomically (IoError when it cannot).
void write_text_file(const std::filesystem::path& file, const std::string& text);
void write_markdown(const Report& r, const std::filesystem::path& file);
bool write_plot(const Report& r, const std::filesystem::path& dir);  // speed_vs_error.png
void write_html(const Report& r, const std::filesystem::path& file, bool have_plot);

int run(const Options& o);

}  // namespace lmm::bench

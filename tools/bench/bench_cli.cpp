// `lmm bench` options (see bench_cli.h).
#include "tools/bench/bench_cli.h"

#include <fmt/format.h>

#include "tools/cli_checks.h"

namespace lmm::bench {

CLI::App* add_subcommand(CLI::App& app, Options& o) {
  CLI::App* b = app.add_subcommand(
      "bench",
      "The paper's experiment: times and errors of rt and of lmm with every usable visibility "
      "module over scene x size x h x r/h; writes bench.csv, results.md, speed_vs_error.png "
      "and index.html to --out");
  // Given empty, a folder would read as the current one or the default.
  b->add_option("--out", o.out, "Output folder (created)")
      ->capture_default_str()
      ->check(non_empty("give a folder, or leave the option out (default bench-out)"));
  b->add_option("--scenes-dir", o.scenes_dir,
                "Folder of the scenes (default: ./scenes if it has gazebo.json, else the source "
                "tree's scenes/)")
      ->check(non_empty("give a folder, or leave the option out"));
  b->add_option("--scenes", o.scenes, "Scene names (files NAME.json), comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  b->add_option("--sizes", o.sizes, "Square image sizes in pixels, comma-separated")
      ->delimiter(',')
      ->check(CLI::Range(8, 16384))
      ->capture_default_str();
  b->add_option("--h", o.h, "Light-mesh steps h, comma-separated")
      ->delimiter(',')
      ->check(kPositiveNumber)
      ->capture_default_str();
  b->add_option("--r-over-h", o.r_over_h, "Interpolation radii r/h, comma-separated")
      ->delimiter(',')
      ->check(kPositiveNumber)
      ->capture_default_str();
  b->add_option("--methods", o.methods,
                "Methods, comma-separated: rt, lmm+MODULE (or MODULE), lmm+MODULE:light (with "
                "--penumbra light), area:N (N light samples). Default: rt, lmm+embree, lmm with "
                "every other usable module except the slow `reference`, area:4, area:16, area:64, "
                "lmm+embree:light")
      ->delimiter(',');
  b->add_option("--reference", o.reference,
                fmt::format("The soft-shadow reference every run is measured against: area:N, "
                            "method area with N light samples (default area:{}); cached",
                            kDefaultReferenceSamples))
      ->check(non_empty(
          fmt::format("give area:N, or leave the option out (area:{})", kDefaultReferenceSamples)));
  b->add_option("--cache-dir", o.cache_dir,
                "Where references are cached (default: $LMM_CACHE_DIR, else "
                "$XDG_CACHE_HOME/lmm, else ~/.cache/lmm, else $TMPDIR/lmm-cache)")
      ->check(non_empty("give a folder, or leave the option out"));
  b->add_flag("--no-cache", o.no_cache,
              "Render the references again (and replace the cached ones)");
  b->add_flag("--check-reference", o.check_reference,
              "Also render the reference with 4x the samples (cached too) and say in the notes "
              "whether the two differ by less than a tenth of the smallest RMSE reported");
  b->add_flag("!--no-equal-time", o.equal_time,
              "Skip the area run of equal cost that each lmm row otherwise gets");
  b->add_option("--repeat", o.repeat, "Repetitions of each run (median and min..max reported)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  b->add_flag("!--no-rt-beside", o.rt_beside,
              "Render rt before each repetition of every other row and report time / RT as "
              "the median of those pairs' ratios (the default); with this flag, over the rt "
              "row's median instead");
  b->add_option("--threads", o.threads, "Worker threads (default: all cores)")
      ->check(CLI::Range(1, 1024));
  b->add_option("--heat-scale", o.heat_scale,
                "Heat maps: the per-pixel error drawn white (0-1 scale; default 32/255)")
      ->check(kPositiveNumber);
  b->add_option("--thumb", o.thumb, "Longest side of the pictures in the report (0: full size)")
      ->check(CLI::Range(0, 16384))
      ->capture_default_str();
  b->add_option("--node-samples", o.node_samples,
                "Pixels per side sampled for the node-visibility disagreement (0: skip)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  b->add_option("--aa", o.aa,
                "Anti-aliasing of every run, as lmm render --aa (default 1: one sample per "
                "pixel at its centre, as the paper's images)")
      ->check(whole_number_in(1, kMaxAa))
      ->capture_default_str();
  b->add_option("--aa-threshold", o.aa_threshold, "Anti-aliasing threshold, as lmm render's")
      ->check(number_in(0.0, 1.0));
  b->add_flag("--quick", o.quick,
              "Small preset (gazebo at 256x256, h 2, r/h 2.1, one repetition) unless filters "
              "say otherwise; a couple of minutes at most");
  return b;
}

int run_subcommand(const CLI::App& sub, Options& o, int argc, char** argv) {
  if (o.quick) {
    if (!sub.count("--scenes")) o.scenes = {"gazebo"};
    if (!sub.count("--sizes")) o.sizes = {256};
    if (!sub.count("--h")) o.h = {2.0};
    if (!sub.count("--r-over-h")) o.r_over_h = {2.1};
    if (!sub.count("--node-samples")) o.node_samples = 32;
    if (!sub.count("--reference")) o.reference = "area:256";
  }
  if (!o.reference.empty()) o.reference_samples = parse_area_method(o.reference, "--reference");
  o.command_line = "lmm";
  for (int i = 1; i < argc; ++i) o.command_line += std::string(" ") + argv[i];
  return run(o);
}

}  // namespace lmm::bench

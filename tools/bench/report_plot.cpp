// speed_vs_error.png: one point per run, time relative to RT of the same scene
// and size (so that scenes and sizes share one axis) against the error: RMSE
// against RT, the leak, and RMSE against the area-light reference (the
// soft shadows of lights of the scenes' radii). The Pareto front (no other
// point is both faster and more accurate) is drawn over all points of each
// panel; runs without a measure (the area rows' leak) are left out of it. Made by
// gnuplot (pngcairo) from plot.gp and the .dat files left beside it, so the
// plot can be restyled and remade by hand.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

struct Point {
  double x, rmse, leak, area;  // NaN: not measured for this run
};

// Points on the front, sorted by x: each has a smaller error than every
// point at most as slow.
std::vector<Point> pareto(std::vector<Point> p, double Point::*err) {
  std::sort(p.begin(), p.end(), [&](const Point& a, const Point& b) {
    return a.x < b.x || (a.x == b.x && a.*err < b.*err);
  });
  std::vector<Point> front;
  for (const Point& q : p)
    if (!std::isnan(q.*err) && (front.empty() || q.*err < front.back().*err)) front.push_back(q);
  return front;
}

std::string quote(const std::filesystem::path& p) {
  std::string s = "'";
  for (char c : p.string()) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return s + "'";
}

}  // namespace

bool write_plot(const Report& rep, const std::filesystem::path& dir) {
  std::map<std::pair<std::string, int>, const Run*> rt_row;
  for (const Run& r : rep.runs)
    if (r.method == "rt") rt_row[{r.scene, r.size}] = &r;
  // One block per (method, scene): colour by method, symbol by scene.
  std::vector<std::string> methods, scenes = rep.opt.scenes;
  for (const Method& m : rep.plan.methods) methods.push_back(m.name);
  std::string dat, plot_rmse, plot_leak, plot_area;
  std::vector<Point> all;
  int block = 0;
  for (size_t mi = 0; mi < methods.size(); ++mi)
    for (size_t si = 0; si < scenes.size(); ++si) {
      std::string rows;
      for (const Run& r : rep.runs) {
        if (r.method != methods[mi] || r.scene != scenes[si] || !r.vs_rt ||
            !r.equal_time_of.empty())
          continue;
        const double over_rt = r.over_rt(rt_row[{r.scene, r.size}]);
        if (over_rt <= 0) continue;
        const double nan = std::nan("");
        const Point p{over_rt, r.vs_rt->rmse, r.leak ? r.leak->share : nan,
                      r.vs_area ? r.vs_area->rmse : nan};
        all.push_back(p);
        auto v = [](double x) {
          return std::isnan(x) ? std::string("?") : fmt::format("{:.6g}", x);
        };
        rows += fmt::format("{:.6g} {:.6g} {} {} # {} {} h={:g} r/h={:g}\n", p.x, p.rmse, v(p.leak),
                            v(p.area), r.scene, r.size, r.h, r.r_over_h);
      }
      if (rows.empty()) continue;
      dat += fmt::format("# {} {}\n{}\n\n", methods[mi], scenes[si], rows);
      const std::string common = fmt::format(
          "'points.dat' index {} using 1:{{}} with points pt {} ps 1.4 lc {} title "
          "'{} {}'",
          block, 5 + 2 * int(si), int(mi) + 1, methods[mi], scenes[si]);
      plot_rmse += (plot_rmse.empty() ? "" : ", \\\n     ") + fmt::format(fmt::runtime(common), 2);
      plot_leak += (plot_leak.empty() ? "" : ", \\\n     ") + fmt::format(fmt::runtime(common), 3);
      plot_area += (plot_area.empty() ? "" : ", \\\n     ") + fmt::format(fmt::runtime(common), 4);
      ++block;
    }
  write_text_file(dir / "points.dat", dat);
  auto front_file = [&](double Point::*err, const char* name) {
    std::string s = "# Pareto front: time / RT time, error\n";
    for (const Point& p : pareto(all, err)) s += fmt::format("{:.6g} {:.6g}\n", p.x, p.*err);
    write_text_file(dir / name, s);
  };
  front_file(&Point::rmse, "pareto_rmse.dat");
  front_file(&Point::leak, "pareto_leak.dat");
  front_file(&Point::area, "pareto_area.dat");
  const std::string front_style =
      "with linespoints lw 1.5 dt 2 pt 6 ps 2.6 lc rgb 'black' title 'Pareto front'";
  // Errors start at 0; an all-zero panel (e.g. no leak anywhere) gets a
  // fixed range instead of gnuplot's "empty y range" warning.
  auto yrange = [&](double Point::*err) {
    double m = 0;
    for (const Point& q : all)
      if (!std::isnan(q.*err)) m = std::max(m, q.*err);
    return m > 0 ? std::string("set yrange [0:*]\n") : std::string("set yrange [0:0.01]\n");
  };
  std::string machine = rep.machine;
  std::replace(machine.begin(), machine.end(), '\'', ' ');
  std::string gp = fmt::format(
      "# Made by lmm bench; rerun with: gnuplot plot.gp\n"
      "set terminal pngcairo size 2400,700 font 'Sans,10' noenhanced\n"
      "set output 'speed_vs_error.png'\n"
      "set datafile missing '?'\n"
      "set multiplot layout 1,3 title 'lmm bench: speed against error ({})'\n"
      "set logscale x\nset grid\nunset key\n"
      "set xlabel 'time / RT time (same scene and size; log scale)'\n"
      "set ylabel 'RMSE against RT (0-1 scale)'\n{}"
      "set title 'RMSE'\n"
      "plot {}, \\\n     'pareto_rmse.dat' using 1:2 {}\n"
      "set ylabel 'leak: share of pixels off by > 1/255 farther than r from RT shadow edges'\n"
      "set title 'Leak'\n{}"
      "plot {}, \\\n     'pareto_leak.dat' using 1:2 {}\n"
      "set ylabel 'RMSE against the area-light reference (0-1 scale)'\n"
      "set title 'RMSE against real soft shadows (area reference)'\n{}"
      "set key outside right top vertical font 'Sans,9' title 'method, scene (all panels)'\n"
      "plot {}, \\\n     'pareto_area.dat' using 1:2 {}\n"
      "unset multiplot\n",
      machine, yrange(&Point::rmse), plot_rmse, front_style, yrange(&Point::leak), plot_leak,
      front_style, yrange(&Point::area), plot_area, front_style);
  write_text_file(dir / "plot.gp", gp);
  std::error_code ec;
  std::filesystem::remove(dir / "speed_vs_error.png", ec);
  const int rc =
      std::system(fmt::format("cd {} && gnuplot plot.gp > plot.log 2>&1", quote(dir)).c_str());
  return rc == 0 && std::filesystem::exists(dir / "speed_vs_error.png") &&
         std::filesystem::file_size(dir / "speed_vs_error.png") > 0;
}

}  // namespace lmm::bench

// index.html: the tables, the plot, and per scene and size the renders with
// their error heat maps. Links are relative (images/...), so the folder opens
// from the file system and can be moved as a whole.
#include <fmt/format.h>

#include <cmath>

#include "tools/bench/bench.h"

namespace lmm::bench {

namespace {

std::string figure(const std::string& src, const std::string& caption) {
  if (src.empty()) return "";
  return fmt::format(
      "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption>"
      "</figure>\n",
      html_escape(src), html_escape(caption));
}

}  // namespace

void write_html(const Report& rep, const std::filesystem::path& file, bool have_plot) {
  std::string s =
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
      "<title>lmm bench</title>\n<style>\n"
      "body{font-family:sans-serif;margin:1.5em;max-width:110em}\n"
      "table{border-collapse:collapse;margin-bottom:1em;font-size:90%}\n"
      "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}\n"
      "th{background:#eee} .cap{max-width:60em;color:#444}\n"
      "figure{display:inline-block;margin:4px;vertical-align:top}\n"
      "figure img{max-width:320px;image-rendering:pixelated;border:1px solid #ccc}\n"
      "figcaption{font-size:80%;max-width:320px}\n"
      "</style></head><body>\n<h1>lmm bench</h1>\n";
  s += fmt::format("<p>Machine: {}<br>Command: <code>{}</code>, {} repetition(s) per run.</p>\n",
                   html_escape(rep.machine), html_escape(rep.opt.command_line), rep.opt.repeat);
  if (!rep.notes.empty()) {
    s += "<ul>\n";
    for (const auto& n : rep.notes) s += "<li>" + html_escape(n) + "</li>\n";
    s += "</ul>\n";
  }
  s += "<p>Files: <a href=\"bench.csv\">bench.csv</a>, <a href=\"results.md\">results.md</a>, "
       "<a href=\"plot.gp\">plot.gp</a>.</p>\n";
  s += "<h2>Speed against error</h2>\n";
  s += have_plot ? "<p><img src=\"speed_vs_error.png\" alt=\"speed against error\" "
                   "style=\"max-width:100%\"></p>\n"
                 : "<p>(the plot could not be made: see plot.log)</p>\n";
  s += "<h2>Tables</h2>\n";
  for (const Table& t : result_tables(rep)) s += to_html(t);

  s += fmt::format(
      "<h2>Images</h2>\n<p class=\"cap\">Renders in the scene's output encoding; heat maps show "
      "each pixel's largest channel error, black (0) through red and yellow to white (≥ {:.4g}, "
      "{:.0f}/255), shrunk to at most {} pixels by taking the largest error of each block. "
      "Click a picture to open it alone.</p>\n",
      rep.opt.heat_scale, rep.opt.heat_scale * 255.0,
      rep.opt.thumb > 0 ? std::to_string(rep.opt.thumb) : std::string("full size"));
  for (const std::string& scene : rep.opt.scenes)
    for (int size : rep.opt.sizes) {
      s += fmt::format("<h3>{} {}²</h3>\n", html_escape(scene), size);
      // rt and the area rows (the equal-time area runs keep no picture).
      std::string plain;
      for (const Run& r : rep.runs)
        if (r.module.empty() && !r.image.empty() && r.scene == scene && r.size == size)
          plain +=
              figure(r.image, fmt::format("{}, {:.3f} s, RMSE vs area reference {:.4g}", r.method,
                                          r.median_total(), r.vs_area ? r.vs_area->rmse : 0.0));
      s += "<div>" + plain + "</div>\n";
      for (double h : rep.opt.h)
        for (double q : rep.opt.r_over_h) {
          std::string row;
          for (const Run& r : rep.runs) {
            if (r.module.empty() || r.scene != scene || r.size != size ||
                std::fabs(r.h - h) > 1e-9 || std::fabs(r.r_over_h - q) > 1e-9)
              continue;
            row += figure(r.image, fmt::format("{} h={:g} r/h={:g}: {:.3f} s", r.method, h, q,
                                               r.median_total()));
            row += figure(r.heat_rt,
                          fmt::format("{} − rt: RMSE {:.4g}, leak {:.4g}", r.method,
                                      r.vs_rt ? r.vs_rt->rmse : 0.0, r.leak ? r.leak->share : 0.0));
            row += figure(r.leak_map,
                          fmt::format("{} leak map: red = leak, yellow = off within r, grey = RT "
                                      "shadow edges",
                                      r.method));
            if (r.vs_embree && !r.heat_embree.empty())
              row += figure(r.heat_embree, fmt::format("{} − lmm+embree: RMSE {:.4g}", r.method,
                                                       r.vs_embree->rmse));
          }
          if (!row.empty()) s += "<div>\n" + row + "</div>\n";
        }
    }
  s += "</body></html>\n";
  write_text_file(file, s);
}

}  // namespace lmm::bench

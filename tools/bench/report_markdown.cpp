// results.md: the machine, the command, the notes, the tables and the plot.
#include <fmt/format.h>

#include <fstream>

#include "core/error.h"
#include "core/image.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

void write_text_file(const std::filesystem::path& file, const std::string& text) {
  write_file_atomic(file, [&](const std::filesystem::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f.flush()) throw IoError(fmt::format("cannot write {}", file.string()));
  });
}

void write_markdown(const Report& rep, const std::filesystem::path& file) {
  std::string s = "# lmm bench\n\n";
  s += fmt::format("Machine: {}, {} threads.  \nCommand: `{}`, {} repetition(s) per run.\n\n",
                   rep.machine, rep.runs.empty() ? 0 : rep.runs.front().stats.threads,
                   rep.opt.command_line, rep.opt.repeat);
  if (!rep.notes.empty()) {
    s += "Notes:\n\n";
    for (const auto& n : rep.notes) s += "* " + n + "\n";
    s += "\n";
  }
  for (const Method& m : rep.plan.methods)
    if (!m.module.empty())
      s += fmt::format("* `{}`: {} {} — {}\n", m.name, m.info.name, m.info.version,
                       m.info.probe_message);
  s += "\n";
  for (const Table& t : result_tables(rep)) s += to_markdown(t);
  s += "### Speed against error\n\n![speed against error](speed_vs_error.png)\n";
  write_text_file(file, s);
}

}  // namespace lmm::bench

// One line naming the machine a bench ran on (CPU, cores, memory, kernel).
#include <fmt/format.h>
#include <sys/utsname.h>

#include <fstream>
#include <string>
#include <thread>

#include "tools/bench/bench.h"

namespace lmm::bench {

std::string machine_description() {
  std::string cpu = "unknown CPU", line;
  std::ifstream ci("/proc/cpuinfo");
  while (std::getline(ci, line))
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  double gib = 0;
  std::ifstream mi("/proc/meminfo");
  if (std::getline(mi, line)) {
    try {
      gib = std::stod(line.substr(line.find(':') + 1)) / (1024.0 * 1024.0);
    } catch (...) {
    }
  }
  struct utsname u {};
  uname(&u);
  return fmt::format("{}, {} logical CPUs, {:.0f} GiB, {} {}", cpu,
                     std::thread::hardware_concurrency(), gib, u.sysname, u.release);
}

}  // namespace lmm::bench

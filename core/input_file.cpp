// Checked whole-file reads (see input_file.h).
#include "core/input_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace lmm {

const char* file_type_name(unsigned m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO (named pipe)";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

namespace {

std::string reason(int err) {
  return std::error_code(err, std::generic_category()).message();
}

}  // namespace

uint64_t usable_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  uint64_t m = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : uint64_t(1) << 34;
  for (const char* f :
       {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    std::ifstream in(f);
    unsigned long long v = 0;
    if (in >> v && v > 0) m = std::min<uint64_t>(m, v);  // "max" reads as nothing
  }
  struct rlimit rl {};
  if (::getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
    m = std::min<uint64_t>(m, rl.rlim_cur);
  return m;
}

std::string read_input_file(const std::filesystem::path& file, const char* what,
                            uint64_t max_bytes) {
  const std::string name = file.string();
  // O_NONBLOCK: opening a FIFO that has no writer must not wait for one.
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0)
    throw InputError(
        fmt::format("{}: cannot open {}: {}; check the path", name, what, reason(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw InputError(fmt::format("{}: cannot read {}: {}", name, what, reason(err)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError(fmt::format("{}: cannot read {}: it is {}, not a regular file; check the path",
                                 name, what, file_type_name(st.st_mode)));
  }
  const uint64_t size = uint64_t(st.st_size);
  if (size > max_bytes) {
    ::close(fd);
    throw InputError(fmt::format(
        "{}: {} is {:.3g} GB, more than lmm reads as one ({:.3g} GB); check that this is the "
        "right file",
        name, what, double(size) / 1e9, double(max_bytes) / 1e9));
  }
  std::string data(size, '\0');
  size_t used = 0;
  while (used < size) {
    const ssize_t n = ::read(fd, data.data() + used, size - used);
    if (n == 0) break;  // the file shrank meanwhile
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      const int err = errno;
      ::close(fd);
      throw InputError(fmt::format("{}: cannot read {}: {}", name, what, reason(err)));
    }
    used += size_t(n);
  }
  ::close(fd);
  data.resize(used);
  return data;
}

}  // namespace lmm

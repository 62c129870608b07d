// Atomic file replacement: write `.NAME.tmp-PID-N` beside the target, fsync,
// rename over it. In-flight temporaries sit in a fixed registry that a signal
// handler can empty without allocating or locking. Limits: only kSlots writes
// at once and paths under kPathBytes are registered; others work, unregistered.
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "core/error.h"
#include "core/image.h"
#include "core/input_file.h"

namespace lmm {
namespace fs = std::filesystem;

namespace {

constexpr int kSlots = 64;
constexpr size_t kPathBytes = 4096;

// Slot life cycle. The owner moves Free -> Filling -> Armed and back to Free;
// the signal handler only takes Armed -> Removing -> Removed, so it never reads
// a buffer that is being written and the owner never reuses a buffer that the
// handler is still reading.
enum SlotState : int { kFree, kFilling, kArmed, kRemoving, kRemoved };

struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};

// Lock-free atomics are what makes touching them from a signal handler legal.
static_assert(std::atomic<int>::is_always_lock_free);

Slot g_slots[kSlots];
std::atomic<unsigned long> g_counter{0};

std::string os_reason(int err) {
  return std::error_code(err, std::generic_category()).message();
}

// Registration of one temporary for the duration of a write.
class PendingTemp {
 public:
  explicit PendingTemp(const fs::path& tmp) {
    const std::string& s = tmp.native();
    if (s.size() >= kPathBytes) return;
    for (int i = 0; i < kSlots; ++i) {
      int expected = kFree;
      if (g_slots[i].state.compare_exchange_strong(expected, kFilling, std::memory_order_acquire)) {
        std::memcpy(g_slots[i].path, s.c_str(), s.size() + 1);
        g_slots[i].state.store(kArmed, std::memory_order_release);
        slot_ = &g_slots[i];
        return;
      }
    }
  }
  PendingTemp(const PendingTemp&) = delete;
  PendingTemp& operator=(const PendingTemp&) = delete;

  // True once remove_pending_temporaries() has deleted our temporary: renaming
  // whatever is there now could publish a file the interrupt meant to discard.
  bool removed_by_handler() const {
    if (!slot_) return false;
    const int s = slot_->state.load(std::memory_order_acquire);
    return s == kRemoving || s == kRemoved;
  }

  ~PendingTemp() {
    if (!slot_) return;
    for (;;) {
      int s = kArmed;
      if (slot_->state.compare_exchange_weak(s, kFree, std::memory_order_acq_rel)) return;
      if (s == kRemoved) {
        slot_->state.store(kFree, std::memory_order_release);
        return;
      }
      // kRemoving: a handler on another thread is unlinking; it finishes in
      // one system call, so waiting is short.
    }
  }

 private:
  Slot* slot_ = nullptr;
};

void fsync_path(const fs::path& tmp, const fs::path& file) {
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT)
      throw IoError(fmt::format("cannot write {}: the temporary file {} was not created",
                                file.string(), tmp.string()));
    throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(err)));
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(err)));
  }
  ::close(fd);
}

// Makes the rename itself durable. Best effort: some file systems refuse
// fsync on directories, and the data is already safe by then.
void fsync_directory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

void check_output_file(const fs::path& file) {
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  std::error_code ec;
  const fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) {
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
      throw IoError(fmt::format("cannot write {}: cannot access directory {}: {}", file.string(),
                                dir.string(), ec.message()));
    throw IoError(
        fmt::format("cannot write {}: directory {} does not exist", file.string(), dir.string()));
  }
  if (!fs::is_directory(st))
    throw IoError(
        fmt::format("cannot write {}: {} is not a directory", file.string(), dir.string()));
  if (!file.has_filename())
    throw IoError(fmt::format("cannot write {}: not a file name", file.string()));
  if (::access(dir.c_str(), W_OK) != 0)
    throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(errno)));
  struct stat fst {};
  if (::stat(file.c_str(), &fst) != 0) return;  // a new file
  // The file is replaced by a rename: a device or FIFO would be swapped for a
  // regular file (as root, /dev/null itself).
  if (!S_ISREG(fst.st_mode))
    throw IoError(fmt::format(
        "cannot write {}: it exists and is {}, not a regular file; give the path of a file",
        file.string(), file_type_name(fst.st_mode)));
  if ((fst.st_mode & 0222) == 0 || ::access(file.c_str(), W_OK) != 0)
    throw IoError(fmt::format(
        "cannot write {}: the file is write-protected; make it writable (chmod u+w) or remove "
        "it first",
        file.string()));
}

void write_file_atomic(const fs::path& file,
                       const std::function<void(const fs::path& tmp)>& writer) {
  check_output_file(file);
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  std::error_code ec;
  struct stat old {};
  const bool replacing = ::stat(file.c_str(), &old) == 0;

  // Long names are cut so the temporary stays within NAME_MAX (255 bytes).
  std::string name = file.filename().native();
  if (name.size() > 200) name.resize(200);
  const fs::path tmp =
      file.parent_path() / fmt::format(".{}.tmp-{}-{}", name, static_cast<long>(::getpid()),
                                       g_counter.fetch_add(1, std::memory_order_relaxed));

  PendingTemp pending(tmp);  // before the file exists, so it is never unregistered on disk
  try {
    const auto check_interrupt = [&] {
      if (pending.removed_by_handler())
        throw IoError(fmt::format("cannot write {}: interrupted", file.string()));
    };
    writer(tmp);
    check_interrupt();
    // A replaced file keeps its permissions.
    if (replacing && ::chmod(tmp.c_str(), old.st_mode & 07777) != 0)
      throw IoError(fmt::format("cannot write {}: {}", file.string(), os_reason(errno)));
    fsync_path(tmp, file);
    check_interrupt();
    fs::rename(tmp, file, ec);
    if (ec) throw IoError(fmt::format("cannot write {}: {}", file.string(), ec.message()));
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  fsync_directory(dir);
}

void remove_pending_temporaries() noexcept {
  for (Slot& slot : g_slots) {
    int expected = kArmed;
    if (slot.state.compare_exchange_strong(expected, kRemoving, std::memory_order_acq_rel)) {
      ::unlink(slot.path);
      slot.state.store(kRemoved, std::memory_order_release);
    }
  }
}

}  // namespace lmm

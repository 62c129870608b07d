// Reading an input file (scene, mesh, image) whole, after checking that it is
// a regular file of plausible size: a device (/dev/zero), a FIFO without a
// writer or a directory is refused at once instead of read without end.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

namespace lmm {

// The bytes of `file`. `what` names it in messages ("scene file", "mesh
// file"); beyond `max_bytes` it is refused with its size. Throws InputError
// starting with the file name.
std::string read_input_file(const std::filesystem::path& file, const char* what,
                            uint64_t max_bytes);

// "a directory", "a character device", ... for a stat() st_mode.
const char* file_type_name(unsigned mode);

// The memory this process may use: physical memory (sysconf), or less where
// a cgroup or RLIMIT_AS says so. Bounds input files and the render's large
// buffers (pipeline/memory_estimate.h).
uint64_t usable_memory_bytes();

}  // namespace lmm

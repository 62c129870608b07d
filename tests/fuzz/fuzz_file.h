// Shared harness of the fuzz targets whose loader reads a file from disk
// (fuzz_scene, fuzz_gltf): a private folder per process, made once and
// removed at exit, holding the files an input may name; the input written
// there; and the one acceptable failure, an InputError whose message starts
// with the file's name (a message without it tells the user nothing).
// Anything else (a crash, a sanitizer report, another exception) is a bug.
#pragma once
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "core/error.h"

namespace lmm::fuzz {

inline std::filesystem::path& folder_path() {
  static std::filesystem::path dir;
  return dir;
}

// The folder lmm-fuzz-NAME-PID under the temporary directory, filled by
// populate(folder) on the first call.
inline const std::filesystem::path& private_folder(const char* name,
                                                   void (*populate)(const std::filesystem::path&)) {
  std::filesystem::path& dir = folder_path();
  if (dir.empty()) {
    dir = std::filesystem::temp_directory_path() /
          ("lmm-fuzz-" + std::string(name) + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    populate(dir);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(folder_path(), ec);
    });
  }
  return dir;
}

// Writes the input to `file`, calls load(file) and checks a rejection's
// message; load aborts itself on a wrong result.
template <class Load>
int run_file(const std::filesystem::path& file, const uint8_t* data, size_t size, Load&& load) {
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  }
  try {
    load(file);
  } catch (const InputError& e) {
    if (std::string(e.what()).find(file.string()) != 0) {
      std::fprintf(stderr, "message does not start with the input file: %s\n", e.what());
      std::abort();
    }
  }
  std::filesystem::remove(file);
  return 0;
}

}  // namespace lmm::fuzz

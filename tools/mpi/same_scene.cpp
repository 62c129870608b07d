// Every process of a distributed job must render the same scene: its file
// (and the meshes it names) can differ between hosts, so each process hashes
// what it loaded and compares with process 0's (tools/mpi/mpi_peers.h).
#include <fmt/format.h>

#include <cstring>
#include <fstream>
#include <iterator>

#include "core/error.h"
#include "tools/mpi/mpi_peers.h"

namespace lmm {

namespace {

struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  template <class T>
  void add_vector(const std::vector<T>& v) {
    const uint64_t n = v.size();
    add(&n, sizeof n);
    add(v.data(), v.size() * sizeof(T));
  }
};

}  // namespace

uint64_t scene_digest(const Scene& scene) {
  Fnv f;
  std::ifstream in(scene.file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  f.add_vector(std::vector<char>(text.begin(), text.end()));
  // The geometry as loaded: mesh files the scene names are part of it.
  for (const Object& o : scene.objects) {
    f.add_vector(o.positions);
    f.add_vector(o.triangles);
    f.add_vector(o.vertex_normals);
  }
  return f.h;
}

void check_same_scene(Peers& peers, const Scene& scene) {
  const uint64_t mine = scene_digest(scene);
  const std::string bytes(reinterpret_cast<const char*>(&mine), sizeof mine);
  const std::vector<std::string> all = peers.all_gather(bytes);
  uint64_t first = 0;
  std::memcpy(&first, all[0].data(), sizeof first);
  if (mine != first)
    throw InputError(fmt::format(
        "{}: the scene this process (rank {} of {}, host {}) loaded differs from rank 0's "
        "(digest {:016x}, rank 0 {:016x}): every host must have the same scene file and mesh "
        "files",
        scene.file.string(), peers.rank(), peers.size(), peers.host(), mine, first));
}

void check_same_settings(Peers& peers, const std::string& settings) {
  const std::vector<std::string> all = peers.all_gather(settings);
  for (size_t r = 1; r < all.size(); ++r) {
    if (all[r] == all[0]) continue;
    // The first line that differs, for the message.
    const auto lines = [](const std::string& s) {
      std::vector<std::string> out(1);
      for (char c : s) c == '\n' ? (void)out.emplace_back() : out.back().push_back(c);
      return out;
    };
    const std::vector<std::string> a = lines(all[0]), b = lines(all[r]);
    size_t i = 0;
    while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
    throw InputError(fmt::format(
        "the settings of rank {} of {} differ from rank 0's ({}: rank 0 {}, rank {} {}): "
        "give every process the same options",
        r, peers.size(), i < a.size() ? a[i].substr(0, a[i].find('=')) : "settings",
        i < a.size() ? a[i].substr(a[i].find('=') + 1) : "(none)", r,
        i < b.size() ? b[i].substr(b[i].find('=') + 1) : "(none)"));
  }
}

}  // namespace lmm

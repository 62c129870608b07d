// The bench's area-light reference (bench.h): method area with many samples,
// paid once per machine. Cache entries are PFM files (float, exact) named by
// the scene and a digest of what the render depends on: the scene's content
// as loaded (camera and size, lights with their radii, materials, every
// vertex and triangle), the sample count and the sampling's version.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "core/error.h"
#include "pipeline/render.h"
#include "tools/bench/bench.h"

namespace lmm::bench {

namespace fs = std::filesystem;

namespace {

// Bump when method area's images change (sampling, ray packing): old cache
// entries then miss. 2: sample rays packed across a block's points; 3:
// polynomial sine and cosine, cosine of the ray's own direction; 4: the R2
// shift taken in float.
constexpr int kAreaSamplingVersion = 4;

// 64-bit FNV-1a over the bytes fed to it.
struct Digest {
  uint64_t h = 0xcbf29ce484222325ull;
  void bytes(const void* p, size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 0x100000001b3ull;
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(v.size());
    if (!v.empty()) bytes(v.data(), v.size() * sizeof(T));
  }
};

// The cache folder: --cache-dir, else $LMM_CACHE_DIR, else
// $XDG_CACHE_HOME/lmm, else $HOME/.cache/lmm, else the temporary folder's
// lmm-cache; with where it came from, for messages.
struct CacheDir {
  fs::path path;
  std::string named;
};
CacheDir cache_dir(const Options& o) {
  if (!o.cache_dir.empty()) return {o.cache_dir, "--cache-dir " + o.cache_dir.string()};
  if (const char* d = std::getenv("LMM_CACHE_DIR"); d && *d)
    return {d, fmt::format("LMM_CACHE_DIR={}", d)};
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d)
    return {fs::path(d) / "lmm", fmt::format("XDG_CACHE_HOME={} (the cache is its lmm folder)", d)};
  if (const char* d = std::getenv("HOME"); d && *d)
    return {fs::path(d) / ".cache" / "lmm", fmt::format("HOME={} (the cache is ~/.cache/lmm)", d)};
  const fs::path tmp = fs::temp_directory_path() / "lmm-cache";
  return {tmp, fmt::format("the temporary folder's lmm-cache ({})", tmp.string())};
}

}  // namespace

void check_cache_dir(const Options& o) {
  const CacheDir cache = cache_dir(o);
  const fs::path dir = cache.path / "references";
  // The folders this makes are removed again: a bench that fails later
  // leaves the file system as it was (the first reference makes them).
  std::vector<fs::path> made;
  std::error_code ec;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    made.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  std::string why = ec ? ec.message() : "";
  if (!ec) {
    // Made or there, it must also take a file: the first reference is
    // written only after its render, which can take minutes.
    const fs::path probe = dir / fmt::format(".write-test-{}", ::getpid());
    if (!std::ofstream(probe)) why = "a file cannot be written there";
    fs::remove(probe, ec);
  }
  for (const fs::path& p : made) fs::remove(p, ec);  // deepest first; only if empty
  if (!why.empty())
    throw InputError(fmt::format(
        "{}: cannot keep the area references in {}: {}; give a writable folder with --cache-dir",
        cache.named, dir.string(), why));
}

std::string reference_key(const Scene& s, int samples) {
  Digest d;
  d.pod(kAreaSamplingVersion), d.pod(samples);
  const Camera& c = s.camera;
  d.pod(c.eye), d.pod(c.look_at), d.pod(c.up), d.pod(c.fov_y_deg), d.pod(c.width), d.pod(c.height);
  d.pod(s.background), d.pod(s.ambient), d.pod(s.max_depth);
  if (s.render.aa > 1) d.pod(s.render.aa), d.pod(s.render.aa_threshold);  // 1: the keys before AA
  for (const PointLight& l : s.lights) d.pod(l.position), d.pod(l.intensity), d.pod(l.radius);
  for (const Material& m : s.materials)
    d.pod(m.kd), d.pod(m.ka), d.pod(m.ks), d.pod(m.kt), d.pod(m.ior);
  for (const Object& o : s.objects) {
    d.pod(o.material), d.pod(o.smooth);
    d.vec(o.positions), d.vec(o.triangles), d.vec(o.vertex_normals);
  }
  return fmt::format("{:016x}", d.h);
}

fs::path reference_file(const Scene& scene, const std::string& scene_name, int samples,
                        const Options& o) {
  const fs::path dir = cache_dir(o).path / "references";
  return dir / fmt::format("{}_{}x{}_area{}_{}.pfm", scene_name, scene.camera.width,
                           scene.camera.height, samples, reference_key(scene, samples));
}

std::optional<Image> cached_reference(const Scene& scene, const fs::path& file, const Options& o) {
  std::error_code ec;
  if (o.no_cache || !fs::is_regular_file(file, ec)) return std::nullopt;
  try {
    Image img = read_image(file);
    if (img.width == scene.camera.width && img.height == scene.camera.height) return img;
  } catch (const std::exception&) {
    // A damaged entry is rendered again and replaced.
  }
  return std::nullopt;
}

Image render_reference(const Scene& scene, int samples, int threads, double* seconds) {
  Scene s = scene;
  s.render.method = "area";
  s.render.light_samples = samples;
  RenderOptions ro;
  ro.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  Image img = render(s, ro).image;
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return img;
}

void store_reference(const Image& img, const fs::path& file, const Options& o) {
  const fs::path dir = file.parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(
        fmt::format("{}: cannot create {}: {}; give a writable folder with --cache-dir",
                    cache_dir(o).named, dir.string(), ec.message()));
  write_image(img, file, Encoding::Linear);
}

Reference area_reference(const Scene& scene, const std::string& scene_name, int samples,
                         const Options& o) {
  Reference ref;
  ref.file = reference_file(scene, scene_name, samples, o);
  if (std::optional<Image> img = cached_reference(scene, ref.file, o)) {
    ref.image = std::move(*img);
    ref.from_cache = true;
    return ref;
  }
  ref.image = render_reference(scene, samples, o.threads, &ref.seconds);
  store_reference(ref.image, ref.file, o);
  return ref;
}

}  // namespace lmm::bench

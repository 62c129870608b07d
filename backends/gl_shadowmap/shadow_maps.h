// Omnidirectional shadow maps of one point light and node lookups (paper §3,
// steps 3 and 7.2-7.5).
//
// The light's sphere of directions is split into the six cube faces (face
// 2a + s looks along axis a, sign + for s = 0); a node belongs to the face
// of its largest light-relative coordinate. Only faces that hold needed nodes
// are rendered, and only the bounding rectangle of their nodes' texels
// (scissor): what the frame needs, no more. A face is an R32F layer of a 2D
// array texture holding, per texel, the distance from the light to the
// nearest opaque surface through the texel centre plus a slope bias; depth is
// reversed float Z with an infinite far plane, used only to find the nearest.
//
// Lookup (7.2-7.5): d = |x - L| (double), the texel of x on its face, lit iff
// d <= map + tolerance + 2e-6 d; in shadow, the blocker lies d - map from x
// (query_blockers, for `--penumbra light`). Either on the CPU after reading the
// rendered rectangles back (lookup=cpu, kept per light and face so later
// lazy queries reuse them), or by a compute shader over the nodes
// (lookup=gpu: no map readback, nodes up and results down).
//
// Edge rays (lookup=cpu with an exact kernel given, option edge_rays=1): a
// node whose comparison differs from that against any texel of its 3x3
// neighbourhood (or whose neighbourhood leaves the face) lies within about a
// texel footprint of a shadow edge in the map, where the map's answer is
// uncertain; such nodes are re-tested with an exact Embree occlusion ray to
// the light over the opaque objects (the embree module's tolerance rules).
// The GPU lookup has no such fallback.
#pragma once
#include <epoxy/gl.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backends/gl_shadowmap/gl_program.h"
#include "backends/gl_shadowmap/gl_scene.h"

namespace lmm {
class EmbreeKernel;
}

namespace lmm::gl {

struct ShadowOptions {
  int size = 1024;         // texels per face edge
  double slope = 1.5;      // slope-bias factor over half a texel's depth change
  double slope_max = 8.0;  // the slope bias is at most this many texel footprints
  bool gpu_lookup = false;
  double cache_mb = 1024;  // CPU copies of rendered faces kept at most
  bool cull = true;        // draw only triangles that can reach the rendered rectangle
  bool edge_rays = true;   // lookup=cpu: exact rays for nodes beside a shadow edge in the map
};

struct PassRecord {
  uint32_t light, face, x0, y0, w, h;
  double gpu_ms;
};

struct ShadowStats {
  uint64_t faces_rendered = 0, texels_rendered = 0, nodes = 0, queries = 0;
  uint64_t triangles_drawn = 0;  // after culling to each pass's pyramid
  double cull_ms = 0;
  double gpu_ms = 0, readback_ms = 0, upload_ms = 0, lookup_ms = 0, lookup_gpu_ms = 0;
  double query_ms = 0;             // wall time inside query(), all of it
  uint64_t edge_rays = 0;          // nodes re-tested by an exact ray (edge_rays=1)
  uint64_t edge_blockers = 0;      // of them, dark with no blocker in their texel: a closest hit
  double edge_ms = 0;              // finding them and tracing their rays
  std::vector<PassRecord> passes;  // the first kMaxPassRecords
  static constexpr size_t kMaxPassRecords = 48;
};

class ShadowMaps {
 public:
  // The context must be current; throws std::runtime_error naming the limit hit.
  // `exact`: Embree over the opaque objects, for the edge rays (lookup=cpu);
  // nullptr: the map's answer everywhere. It must outlive the maps.
  ShadowMaps(const SceneGeometry& g, GlGeometry& geo, const ShadowOptions& opt,
             const EmbreeKernel* exact = nullptr);
  ~ShadowMaps();
  ShadowMaps(const ShadowMaps&) = delete;
  ShadowMaps& operator=(const ShadowMaps&) = delete;

  // out[i]: 1 lit, 0 in shadow. dist (may be null): the distance from node
  // i to its blocker, INFINITY where lit; from the map, the surface nearest
  // the light through the node's texel (its slope bias included, so up to
  // that bias short), where the host's rays give the one nearest the node:
  // the two differ only where several occluders overlap. A node the edge
  // rays find dark behind a texel that saw no blocker: its exact closest hit.
  void query(uint32_t light, const float* points, uint32_t count, float* out,
             float* dist = nullptr);
  const ShadowStats& stats() const { return st_; }
  int size() const { return N_; }

  // The face frames (also used by the tests): rows right, up, forward.
  static const double kRight[6][3], kUp[6][3], kForward[6][3];

 private:
  struct Rect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // texels [x0, x1) x [y0, y1)
    bool empty() const { return x1 <= x0 || y1 <= y0; }
    bool covers(const Rect& o) const {
      return !empty() && x0 <= o.x0 && y0 <= o.y0 && x1 >= o.x1 && y1 >= o.y1;
    }
  };
  struct FaceCopy {  // lookup=cpu: a face's rendered rectangle, read back
    Rect rect;
    std::vector<float> texels;
  };
  void render_face(uint32_t light, int face, const Rect& r);
  // The opaque triangles that can cover a texel centre of rect r of face f
  // (those not wholly outside one plane of the rectangle's pyramid), into
  // cull_ebo_; returns their count.
  uint32_t cull(uint32_t light, int face, const Rect& r);
  void read_back(uint32_t light, int face, const Rect& r);
  void evict_other_lights(uint32_t light);
  // Exact occlusion rays from the nodes idx to the light: out[i] = 1 or 0.
  void edge_rays(uint32_t light, const float* points, const std::vector<uint32_t>& idx, float* out);

  const SceneGeometry& g_;
  GlGeometry& geo_;
  ShadowOptions opt_;
  const EmbreeKernel* exact_;
  int N_;
  double near_;
  GLuint tex_ = 0, depth_ = 0, fbo_ = 0, prog_ = 0, lookup_prog_ = 0;
  std::unique_ptr<GpuTimer> timer_;
  GLuint node_buf_ = 0, out_buf_ = 0, blk_buf_ = 0, cull_vao_ = 0, cull_ebo_ = 0;
  size_t cull_cap_ = 0;
  std::vector<uint8_t> outside_;  // per vertex: outside bits of the current pyramid
  std::vector<uint32_t> culled_;  // indices of the triangles kept
  size_t node_cap_ = 0;
  GLint u_right_, u_up_, u_fwd_, u_near_, u_foot_, u_slope_, u_slope_max_;
  std::array<uint32_t, 6> layer_light_;  // which light each layer holds now
  std::array<Rect, 6> layer_rect_;
  std::vector<std::array<FaceCopy, 6>> copies_;  // per light (lookup=cpu)
  size_t copied_texels_ = 0;
  ShadowStats st_;
};

}  // namespace lmm::gl

// Cube-face shadow maps and node lookups (see shadow_maps.h).
#include "backends/gl_shadowmap/shadow_maps.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "backends/gl_shadowmap/gl_program.h"
#include "core/embree/embree_kernel.h"

namespace lmm::gl {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const char* kVertex = R"(#version 450 core
layout(location = 0) in vec3 pos;  // relative to the light
uniform vec3 right_, up_, fwd_;
uniform float near_;
out vec3 rel;
void main() {
  rel = pos;
  // 90-degree frustum along fwd_; reversed Z: depth = near / distance along fwd_.
  gl_Position = vec4(dot(right_, pos), dot(up_, pos), near_, dot(fwd_, pos));
}
)";

// Distance to the light plus the slope bias: half a texel's change of that
// distance across the surface, capped at slope_max texel footprints.
const char* kFragment = R"(#version 450 core
in vec3 rel;
uniform float foot_;  // a texel's footprint per unit distance (2 / N)
uniform float slope_, slope_max_;
layout(location = 0) out float dist;
void main() {
  float d = length(rel);
  float s = 0.5 * (abs(dFdxFine(d)) + abs(dFdyFine(d)));
  dist = d + min(slope_ * s, slope_max_ * foot_ * d);
}
)";

// Steps 7.2-7.5 on the GPU: the node's face comes from the CPU (which chose
// the rendered rectangles from it), the rest is computed here.
const char* kLookup = R"(#version 450 core
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Nodes { vec4 nodes[]; };
layout(std430, binding = 1) writeonly buffer Vis { float vis[]; };
layout(std430, binding = 2) writeonly buffer Blk { float blk[]; };
layout(binding = 0) uniform sampler2DArray maps;
uniform uint count_;
uniform uint blockers_;  // 1: blk[i] = the blocker's distance from the node (query_blockers)
uniform int size_;
uniform float tol_;
uniform vec3 rights_[6], ups_[6], fwds_[6];
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count_) return;
  vec4 n = nodes[i];
  uint f = floatBitsToUint(n.w);
  const float inf = uintBitsToFloat(0x7f800000u);
  if (f > 5u) {
    vis[i] = 1.0;
    if (blockers_ != 0u) blk[i] = inf;
    return;
  }
  vec3 p = n.xyz;
  float fw = dot(fwds_[f], p);
  vec2 ndc = vec2(dot(rights_[f], p), dot(ups_[f], p)) / fw;
  ivec2 t = clamp(ivec2(floor((ndc * 0.5 + 0.5) * float(size_))), ivec2(0), ivec2(size_ - 1));
  float m = texelFetch(maps, ivec3(t, int(f)), 0).r;
  float d = length(p);
  const bool lit = d <= m + tol_ + 2e-6 * d;
  vis[i] = lit ? 1.0 : 0.0;
  if (blockers_ != 0u) blk[i] = lit ? inf : d - m;
}
)";

constexpr float kEmpty = 3.0e38f;  // a texel that sees no surface

// fn(begin, end) over [0, n) in chunks on up to all cores (the per-node CPU
// work: at millions of nodes it is as large as the GPU passes on llvmpipe).
// No GL calls inside: the context is current on the calling thread only.
template <class Fn>
void parallel_chunks(uint32_t n, Fn&& fn) {
  const uint32_t threads =
      std::clamp<uint32_t>(n / 65536, 1, std::max(1u, std::thread::hardware_concurrency()));
  if (threads == 1) {
    fn(0u, n);
    return;
  }
  std::vector<std::thread> pool;
  const uint32_t step = (n + threads - 1) / threads;
  for (uint32_t t = 1; t < threads; ++t)
    pool.emplace_back([&, t] { fn(std::min(n, t * step), std::min(n, (t + 1) * step)); });
  fn(0u, std::min(n, step));
  for (std::thread& th : pool) th.join();
}

}  // namespace

// Face 2a + s looks along +axis a (s = 0) or -axis a (s = 1); right = fwd x up.
const double ShadowMaps::kForward[6][3] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                           {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
const double ShadowMaps::kUp[6][3] = {{0, 1, 0}, {0, 1, 0}, {0, 0, 1},
                                      {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
const double ShadowMaps::kRight[6][3] = {{0, 0, -1}, {0, 0, 1}, {1, 0, 0},
                                         {-1, 0, 0}, {1, 0, 0}, {-1, 0, 0}};

ShadowMaps::ShadowMaps(const SceneGeometry& g, GlGeometry& geo, const ShadowOptions& opt,
                       const EmbreeKernel* exact)
    : g_(g), geo_(geo), opt_(opt), exact_(opt.edge_rays ? exact : nullptr), N_(opt.size) {
  GLint max_tex = 0, max_rb = 0, max_layers = 0;
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  if (N_ > max_tex || N_ > max_rb)
    throw std::runtime_error("gl-shadowmap: size=" + std::to_string(N_) +
                             " exceeds this GL's largest texture (" +
                             std::to_string(std::min(max_tex, max_rb)) + ")");
  // The near plane: far below any distance that matters (reversed float Z
  // keeps the depth order exact enough down there).
  near_ = std::max(1e-7 * g.radius, 1e-30);
  layer_light_.fill(UINT32_MAX);
  copies_.resize(g.lights.size());

  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &tex_);
  glTextureStorage3D(tex_, 1, GL_R32F, N_, N_, 6);
  glTextureParameteri(tex_, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(tex_, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glCreateRenderbuffers(1, &depth_);
  glNamedRenderbufferStorage(depth_, GL_DEPTH_COMPONENT32F, N_, N_);
  glCreateFramebuffers(1, &fbo_);
  glNamedFramebufferRenderbuffer(fbo_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
  glNamedFramebufferTextureLayer(fbo_, GL_COLOR_ATTACHMENT0, tex_, 0, 0);
  if (glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("gl-shadowmap: the R32F + depth32F framebuffer is incomplete here");
  prog_ = make_program("gl-shadowmap shadow pass", kVertex, kFragment);
  u_right_ = glGetUniformLocation(prog_, "right_");
  u_up_ = glGetUniformLocation(prog_, "up_");
  u_fwd_ = glGetUniformLocation(prog_, "fwd_");
  u_near_ = glGetUniformLocation(prog_, "near_");
  u_foot_ = glGetUniformLocation(prog_, "foot_");
  u_slope_ = glGetUniformLocation(prog_, "slope_");
  u_slope_max_ = glGetUniformLocation(prog_, "slope_max_");
  if (opt_.gpu_lookup) {
    lookup_prog_ = make_compute_program("gl-shadowmap lookup", kLookup);
    glCreateBuffers(1, &node_buf_);
    glCreateBuffers(1, &out_buf_);
    glCreateBuffers(1, &blk_buf_);
  }
  glCreateBuffers(1, &cull_ebo_);
  glCreateVertexArrays(1, &cull_vao_);
  glVertexArrayAttribFormat(cull_vao_, 0, 3, GL_FLOAT, GL_FALSE, 0);
  glVertexArrayAttribBinding(cull_vao_, 0, 0);
  glEnableVertexArrayAttrib(cull_vao_, 0);
  glVertexArrayElementBuffer(cull_vao_, cull_ebo_);
  timer_ = std::make_unique<GpuTimer>();
  check_gl("gl-shadowmap: shadow-map setup");
  // llvmpipe compiles a program's code at its first draw: do that here, in
  // set_scene (stage lightmesh.setup), with one texel of one face, so that
  // the fill stage pays for maps only. The pass is not counted.
  if (!g.lights.empty()) {
    const ShadowStats keep = st_;
    render_face(0, 0, {0, 0, 1, 1});
    layer_light_.fill(UINT32_MAX);
    st_ = keep;
  }
}

ShadowMaps::~ShadowMaps() {
  glDeleteVertexArrays(1, &cull_vao_);
  glDeleteBuffers(1, &cull_ebo_);
  glDeleteBuffers(1, &node_buf_);
  glDeleteBuffers(1, &out_buf_);
  glDeleteBuffers(1, &blk_buf_);
  glDeleteProgram(lookup_prog_);
  glDeleteProgram(prog_);
  glDeleteFramebuffers(1, &fbo_);
  glDeleteRenderbuffers(1, &depth_);
  glDeleteTextures(1, &tex_);
}

uint32_t ShadowMaps::cull(uint32_t light, int face, const Rect& r) {
  auto t0 = Clock::now();
  const glm::dvec3 L = g_.lights[light];
  const glm::dvec3 R(kRight[face][0], kRight[face][1], kRight[face][2]);
  const glm::dvec3 U(kUp[face][0], kUp[face][1], kUp[face][2]);
  const glm::dvec3 F(kForward[face][0], kForward[face][1], kForward[face][2]);
  // The rectangle's edges in NDC, half a texel wider for rounding.
  const double u0 = (r.x0 - 0.5) * 2.0 / N_ - 1.0, u1 = (r.x1 + 0.5) * 2.0 / N_ - 1.0;
  const double v0 = (r.y0 - 0.5) * 2.0 / N_ - 1.0, v1 = (r.y1 + 0.5) * 2.0 / N_ - 1.0;
  outside_.resize(g_.positions.size());
  for (size_t i = 0; i < g_.positions.size(); ++i) {
    const glm::dvec3 p = g_.positions[i] - L;
    const double fw = glm::dot(F, p), u = glm::dot(R, p), v = glm::dot(U, p);
    outside_[i] = uint8_t((u < u0 * fw) | (u > u1 * fw) << 1 | (v < v0 * fw) << 2 |
                          (v > v1 * fw) << 3 | (fw < near_) << 4);
  }
  culled_.clear();
  const uint32_t* idx = g_.indices.data();
  for (uint32_t t = 0; t < g_.opaque_triangles; ++t) {
    const uint32_t a = idx[3 * t], b = idx[3 * t + 1], c = idx[3 * t + 2];
    if (outside_[a] & outside_[b] & outside_[c]) continue;  // wholly beyond one plane
    culled_.insert(culled_.end(), {a, b, c});
  }
  if (culled_.size() > cull_cap_) {
    cull_cap_ = culled_.size();
    glNamedBufferData(cull_ebo_, GLsizeiptr(cull_cap_ * 4), nullptr, GL_DYNAMIC_DRAW);
  }
  if (!culled_.empty())
    glNamedBufferSubData(cull_ebo_, 0, GLsizeiptr(culled_.size() * 4), culled_.data());
  st_.cull_ms += ms_since(t0);
  return uint32_t(culled_.size() / 3);
}

void ShadowMaps::render_face(uint32_t light, int face, const Rect& r) {
  double up_s = 0;
  const GLuint vbo = geo_.use_origin(g_.lights[light], &up_s);  // kept per light
  st_.upload_ms += 1e3 * up_s;
  glVertexArrayVertexBuffer(cull_vao_, 0, vbo, 0, 3 * sizeof(float));
  const uint32_t ntri = opt_.cull ? cull(light, face, r) : g_.opaque_triangles;
  glNamedFramebufferTextureLayer(fbo_, GL_COLOR_ATTACHMENT0, tex_, 0, face);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, N_, N_);
  glEnable(GL_SCISSOR_TEST);
  glScissor(r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0);
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDisable(GL_CULL_FACE);  // both sides of every surface block light
  const float clear_color[4] = {kEmpty, 0, 0, 0};
  const float clear_depth = 0.0f;
  timer_->begin();
  glClearNamedFramebufferfv(fbo_, GL_COLOR, 0, clear_color);
  glClearNamedFramebufferfv(fbo_, GL_DEPTH, 0, &clear_depth);
  glUseProgram(prog_);
  glUniform3f(u_right_, float(kRight[face][0]), float(kRight[face][1]), float(kRight[face][2]));
  glUniform3f(u_up_, float(kUp[face][0]), float(kUp[face][1]), float(kUp[face][2]));
  glUniform3f(u_fwd_, float(kForward[face][0]), float(kForward[face][1]), float(kForward[face][2]));
  glUniform1f(u_near_, float(near_));
  glUniform1f(u_foot_, 2.0f / float(N_));
  glUniform1f(u_slope_, float(opt_.slope));
  glUniform1f(u_slope_max_, float(opt_.slope_max));
  glBindVertexArray(opt_.cull ? cull_vao_ : geo_.vao());
  if (ntri) glDrawElements(GL_TRIANGLES, GLsizei(3 * ntri), GL_UNSIGNED_INT, nullptr);
  st_.triangles_drawn += ntri;
  const double gms = timer_->end_ms();
  glDisable(GL_SCISSOR_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  check_gl("gl-shadowmap: shadow pass");
  st_.gpu_ms += gms;
  ++st_.faces_rendered;
  st_.texels_rendered += uint64_t(r.x1 - r.x0) * uint64_t(r.y1 - r.y0);
  if (st_.passes.size() < ShadowStats::kMaxPassRecords)
    st_.passes.push_back({light, uint32_t(face), uint32_t(r.x0), uint32_t(r.y0),
                          uint32_t(r.x1 - r.x0), uint32_t(r.y1 - r.y0), gms});
  layer_light_[size_t(face)] = light;
  layer_rect_[size_t(face)] = r;
}

void ShadowMaps::read_back(uint32_t light, int face, const Rect& r) {
  auto t0 = Clock::now();
  FaceCopy& c = copies_[light][size_t(face)];
  copied_texels_ -= c.texels.size();
  const size_t n = size_t(r.x1 - r.x0) * size_t(r.y1 - r.y0);
  c.texels.resize(n);
  c.rect = r;
  glGetTextureSubImage(tex_, 0, r.x0, r.y0, face, r.x1 - r.x0, r.y1 - r.y0, 1, GL_RED, GL_FLOAT,
                       GLsizei(n * sizeof(float)), c.texels.data());
  check_gl("gl-shadowmap: map readback");
  copied_texels_ += n;
  st_.readback_ms += ms_since(t0);
}

void ShadowMaps::evict_other_lights(uint32_t light) {
  if (double(copied_texels_) * 4.0 <= opt_.cache_mb * 1048576.0) return;
  for (uint32_t l = 0; l < copies_.size(); ++l)
    if (l != light)
      for (FaceCopy& c : copies_[l]) {
        copied_texels_ -= c.texels.size();
        c = FaceCopy{};
      }
}

void ShadowMaps::edge_rays(uint32_t light, const float* points, const std::vector<uint32_t>& idx,
                           float* out) {
  // The embree module's rays (EmbreeKernel::node_transmittance: the segment
  // x -> L in float, surfaces within the tolerance of x and at the light
  // itself not counted) over the opaque objects alone: 1 lit, 0 blocked.
  const glm::vec3 L(g_.lights[light]);
  const float tol = float(g_.tolerance);
  const uint32_t n_all = uint32_t(idx.size());
  parallel_chunks((n_all + 15) / 16, [&](uint32_t begin, uint32_t end) {
    for (uint32_t p = begin; p < end; ++p) {
      const uint32_t base = 16 * p, n = std::min<uint32_t>(16, n_all - base);
      float x[48], T[16];
      for (uint32_t k = 0; k < n; ++k)
        for (int a = 0; a < 3; ++a)
          x[3 * k + uint32_t(a)] = points[3 * idx[base + k] + uint32_t(a)];
      exact_->node_transmittance(x, n, L, tol, T);
      for (uint32_t k = 0; k < n; ++k) out[idx[base + k]] = T[k];
    }
  });
}

void ShadowMaps::query(uint32_t light, const float* points, uint32_t count, float* out,
                       float* dist) {
  auto tq = Clock::now();
  ++st_.queries;
  st_.nodes += count;
  const glm::dvec3 L = g_.lights[light];
  // 7.2-7.3 on the CPU, in double: each node's face, texel and distance.
  struct Ref {
    uint32_t x, y;
    float d;
    uint8_t face;  // 6: the node is the light itself (lit)
  };
  std::vector<Ref> refs(count);
  std::array<Rect, 6> need;
  for (Rect& r : need) r = {N_, N_, 0, 0};
  std::mutex merge;
  parallel_chunks(count, [&](uint32_t begin, uint32_t end) {
    std::array<Rect, 6> mine;
    for (Rect& r : mine) r = {N_, N_, 0, 0};
    for (uint32_t i = begin; i < end; ++i) {
      const glm::dvec3 p = glm::dvec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - L;
      const glm::dvec3 a = glm::abs(p);
      const int ax = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
      if (a[ax] == 0.0) {
        refs[i] = {0, 0, 0.0f, 6};
        continue;
      }
      const int f = 2 * ax + (p[ax] < 0.0 ? 1 : 0);
      const double fw = a[ax];
      const double u = (kRight[f][0] * p.x + kRight[f][1] * p.y + kRight[f][2] * p.z) / fw;
      const double v = (kUp[f][0] * p.x + kUp[f][1] * p.y + kUp[f][2] * p.z) / fw;
      const uint32_t tx = uint32_t(std::clamp(int(std::floor((u * 0.5 + 0.5) * N_)), 0, N_ - 1));
      const uint32_t ty = uint32_t(std::clamp(int(std::floor((v * 0.5 + 0.5) * N_)), 0, N_ - 1));
      refs[i] = {tx, ty, float(glm::length(p)), uint8_t(f)};
      Rect& r = mine[size_t(f)];
      r.x0 = std::min(r.x0, int(tx)), r.y0 = std::min(r.y0, int(ty));
      r.x1 = std::max(r.x1, int(tx) + 1), r.y1 = std::max(r.y1, int(ty) + 1);
    }
    std::lock_guard<std::mutex> lock(merge);
    for (int f = 0; f < 6; ++f) {
      Rect& r = need[size_t(f)];
      const Rect& m = mine[size_t(f)];
      r = {std::min(r.x0, m.x0), std::min(r.y0, m.y0), std::max(r.x1, m.x1), std::max(r.y1, m.y1)};
    }
  });
  // Step 3: only the faces (and rectangles) that hold needed nodes.
  for (int f = 0; f < 6; ++f) {
    Rect want = need[size_t(f)];
    if (want.empty()) continue;
    const Rect have = opt_.gpu_lookup
                          ? (layer_light_[size_t(f)] == light ? layer_rect_[size_t(f)] : Rect{})
                          : copies_[light][size_t(f)].rect;
    if (have.covers(want)) continue;
    if (!have.empty())  // grow what is there: lazy queries come back to it
      want = {std::min(want.x0, have.x0), std::min(want.y0, have.y0), std::max(want.x1, have.x1),
              std::max(want.y1, have.y1)};
    // A margin of 1/32 of the face (nodes needed later, at mirror hits, lie
    // mostly just beside the frame's): fewer re-renders for lazy queries.
    const int m = std::max(1, N_ / 32);
    want = {std::max(0, want.x0 - m), std::max(0, want.y0 - m), std::min(N_, want.x1 + m),
            std::min(N_, want.y1 + m)};
    render_face(light, f, want);
    if (!opt_.gpu_lookup) {
      read_back(light, f, want);
      evict_other_lights(light);
    }
  }
  const float tol = float(g_.tolerance);
  if (!opt_.gpu_lookup) {
    // 7.4-7.5 on the CPU over the read-back rectangles.
    auto t0 = Clock::now();
    const auto& faces = copies_[light];
    // With edge rays: uncertain[i] = 1 where node i's comparison differs from
    // that against a texel of its 3x3 neighbourhood (a shadow edge in the map
    // within a texel footprint) or the neighbourhood leaves the read-back
    // rectangle (only at a face's border: the rectangle has a margin).
    std::vector<uint8_t> uncertain(exact_ ? count : 0);
    parallel_chunks(count, [&](uint32_t begin, uint32_t end) {
      for (uint32_t i = begin; i < end; ++i) {
        const Ref& r = refs[i];
        if (r.face == 6) {
          out[i] = 1.0f;
          if (dist) dist[i] = INFINITY;
          continue;
        }
        const FaceCopy& c = faces[r.face];
        const size_t w = size_t(c.rect.x1 - c.rect.x0);
        auto lit_by = [&](float m) { return r.d <= m + tol + 2e-6f * r.d; };
        const float m0 =
            c.texels[size_t(r.y - uint32_t(c.rect.y0)) * w + (r.x - uint32_t(c.rect.x0))];
        const bool lit = lit_by(m0);
        out[i] = lit ? 1.0f : 0.0f;
        // The map's blocker: the surface nearest the light through the
        // node's texel, its distance (plus the slope bias) m0 from the light.
        if (dist) dist[i] = lit ? INFINITY : r.d - m0;
        if (!exact_) continue;
        const int x = int(r.x), y = int(r.y);
        if (x - 1 < c.rect.x0 || x + 1 >= c.rect.x1 || y - 1 < c.rect.y0 || y + 1 >= c.rect.y1) {
          uncertain[i] = 1;
          continue;
        }
        const float* row = &c.texels[size_t(y - 1 - c.rect.y0) * w + size_t(x - 1 - c.rect.x0)];
        bool differs = false;
        for (int dy = 0; dy < 3; ++dy, row += w)
          for (int dx = 0; dx < 3; ++dx) differs |= lit_by(row[dx]) != lit;
        uncertain[i] = differs;
      }
    });
    st_.lookup_ms += ms_since(t0);
    if (exact_) {
      auto te = Clock::now();
      std::vector<uint32_t> idx;
      for (uint32_t i = 0; i < count; ++i)
        if (uncertain[i]) idx.push_back(i);
      edge_rays(light, points, idx, out);
      if (dist) {
        // A re-tested node: lit, no blocker; dark where its texel saw no
        // blocker (an occluder between texel centres), its exact closest hit.
        const glm::vec3 Lf(g_.lights[light]);
        for (const uint32_t i : idx) {
          if (out[i] > 0.0f) {
            dist[i] = INFINITY;
          } else if (!(dist[i] < INFINITY)) {
            const glm::vec3 x(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
            dist[i] = exact_->opaque_blocker(x, Lf, tol);
            ++st_.edge_blockers;
          }
        }
      }
      st_.edge_rays += idx.size();
      st_.edge_ms += ms_since(te);
    }
  } else {
    auto t0 = Clock::now();
    std::vector<float> nodes(size_t(count) * 4);
    for (uint32_t i = 0; i < count; ++i) {
      const glm::dvec3 p = glm::dvec3(points[3 * i], points[3 * i + 1], points[3 * i + 2]) - L;
      nodes[4 * i] = float(p.x), nodes[4 * i + 1] = float(p.y), nodes[4 * i + 2] = float(p.z);
      const uint32_t f = refs[i].face;
      std::memcpy(&nodes[4 * i + 3], &f, 4);
    }
    if (count > node_cap_) {
      node_cap_ = std::max<size_t>(count, 1024);
      glNamedBufferData(node_buf_, GLsizeiptr(node_cap_ * 16), nullptr, GL_DYNAMIC_DRAW);
      glNamedBufferData(out_buf_, GLsizeiptr(node_cap_ * 4), nullptr, GL_DYNAMIC_READ);
      glNamedBufferData(blk_buf_, GLsizeiptr(node_cap_ * 4), nullptr, GL_DYNAMIC_READ);
    }
    if (count) glNamedBufferSubData(node_buf_, 0, GLsizeiptr(size_t(count) * 16), nodes.data());
    glUseProgram(lookup_prog_);
    glUniform1ui(glGetUniformLocation(lookup_prog_, "count_"), count);
    glUniform1ui(glGetUniformLocation(lookup_prog_, "blockers_"), dist ? 1u : 0u);
    glUniform1i(glGetUniformLocation(lookup_prog_, "size_"), N_);
    glUniform1f(glGetUniformLocation(lookup_prog_, "tol_"), tol);
    float fr[18], fu[18], ff[18];
    for (int f = 0; f < 6; ++f)
      for (int k = 0; k < 3; ++k)
        fr[3 * f + k] = float(kRight[f][k]), fu[3 * f + k] = float(kUp[f][k]),
                   ff[3 * f + k] = float(kForward[f][k]);
    glUniform3fv(glGetUniformLocation(lookup_prog_, "rights_"), 6, fr);
    glUniform3fv(glGetUniformLocation(lookup_prog_, "ups_"), 6, fu);
    glUniform3fv(glGetUniformLocation(lookup_prog_, "fwds_"), 6, ff);
    glBindTextureUnit(0, tex_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, node_buf_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, out_buf_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, blk_buf_);
    timer_->begin();
    if (count) glDispatchCompute((count + 63) / 64, 1, 1);
    st_.lookup_gpu_ms += timer_->end_ms();
    glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
    if (count) glGetNamedBufferSubData(out_buf_, 0, GLsizeiptr(size_t(count) * 4), out);
    if (count && dist) glGetNamedBufferSubData(blk_buf_, 0, GLsizeiptr(size_t(count) * 4), dist);
    check_gl("gl-shadowmap: GPU lookup");
    st_.lookup_ms += ms_since(t0);
  }
  st_.query_ms += ms_since(tq);
}

}  // namespace lmm::gl

// Camera visibility buffer (see visibility_buffer.h).
#include "backends/gl_shadowmap/visibility_buffer.h"

#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <stdexcept>
#include <vector>

#include "backends/gl_shadowmap/gl_program.h"

namespace lmm::gl {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

const char* kVertex = R"(#version 450 core
layout(location = 0) in vec3 pos;  // relative to the eye
uniform vec3 r_, u_, f_;  // r_ and u_ already divided by t * aspect and t
uniform float near_;
void main() { gl_Position = vec4(dot(r_, pos), dot(u_, pos), near_, dot(f_, pos)); }
)";

const char* kFragment = R"(#version 450 core
layout(location = 0) out uint id;
void main() { id = uint(gl_PrimitiveID) + 1u; }
)";

}  // namespace

VisibilityBuffer::VisibilityBuffer(const SceneGeometry& g, GlGeometry& geo) : g_(g), geo_(geo) {
  prog_ = make_program("gl-shadowmap camera pass", kVertex, kFragment);
  timer_ = std::make_unique<GpuTimer>();
  check_gl("gl-shadowmap: camera setup");
}

VisibilityBuffer::~VisibilityBuffer() {
  glDeleteProgram(prog_);
  glDeleteFramebuffers(1, &fbo_);
  glDeleteRenderbuffers(1, &depth_);
  glDeleteTextures(1, &tex_);
}

void VisibilityBuffer::render(const lmm_camera_desc& cam, uint32_t w, uint32_t h,
                              uint32_t* object_ids, uint32_t* triangle_ids) {
  if (w == 0 || h == 0) return;
  if (w != w_ || h != h_) {
    GLint max_tex = 0, max_rb = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    if (w > uint32_t(std::min(max_tex, max_rb)) || h > uint32_t(std::min(max_tex, max_rb)))
      throw std::runtime_error("camera image " + std::to_string(w) + "x" + std::to_string(h) +
                               " exceeds this GL's largest target (" +
                               std::to_string(std::min(max_tex, max_rb)) +
                               "); use --camera-depth embree");
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &depth_);
    glDeleteTextures(1, &tex_);
    glCreateTextures(GL_TEXTURE_2D, 1, &tex_);
    glTextureStorage2D(tex_, 1, GL_R32UI, GLsizei(w), GLsizei(h));
    glCreateRenderbuffers(1, &depth_);
    glNamedRenderbufferStorage(depth_, GL_DEPTH_COMPONENT32F, GLsizei(w), GLsizei(h));
    glCreateFramebuffers(1, &fbo_);
    glNamedFramebufferTexture(fbo_, GL_COLOR_ATTACHMENT0, tex_, 0);
    glNamedFramebufferRenderbuffer(fbo_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    if (glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("the R32UI + depth32F framebuffer is incomplete here");
    w_ = w, h_ = h;
  }
  // The camera frame exactly as CameraRays builds it (double).
  const glm::dvec3 eye(cam.eye[0], cam.eye[1], cam.eye[2]);
  const glm::dvec3 at(cam.look_at[0], cam.look_at[1], cam.look_at[2]);
  const glm::dvec3 up(cam.up[0], cam.up[1], cam.up[2]);
  const glm::dvec3 f = glm::normalize(at - eye);
  const glm::dvec3 r = glm::normalize(glm::cross(f, up));
  const glm::dvec3 u = glm::cross(r, f);
  const double t = std::tan(cam.fov_y_deg * M_PI / 360.0);
  const double aspect = double(w) / double(h);
  const glm::dvec3 rs = r / (t * aspect), us = u / t;

  double up_s = 0;
  geo_.use_origin(eye, &up_s);
  st_.upload_ms += 1e3 * up_s;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, GLsizei(w), GLsizei(h));
  glDisable(GL_SCISSOR_TEST);
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);  // reversed Z: nearer is greater
  glDisable(GL_CULL_FACE);
  const GLuint zero[4] = {0, 0, 0, 0};
  const float clear_depth = 0.0f;
  timer_->begin();
  glClearNamedFramebufferuiv(fbo_, GL_COLOR, 0, zero);
  glClearNamedFramebufferfv(fbo_, GL_DEPTH, 0, &clear_depth);
  glUseProgram(prog_);
  glUniform3f(glGetUniformLocation(prog_, "r_"), float(rs.x), float(rs.y), float(rs.z));
  glUniform3f(glGetUniformLocation(prog_, "u_"), float(us.x), float(us.y), float(us.z));
  glUniform3f(glGetUniformLocation(prog_, "f_"), float(f.x), float(f.y), float(f.z));
  glUniform1f(glGetUniformLocation(prog_, "near_"), float(std::max(1e-7 * g_.radius, 1e-30)));
  glBindVertexArray(geo_.vao());
  if (g_.triangle_count())
    glDrawElements(GL_TRIANGLES, GLsizei(g_.indices.size()), GL_UNSIGNED_INT, nullptr);
  st_.gpu_ms += timer_->end_ms();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  auto t0 = Clock::now();
  std::vector<uint32_t> ids(size_t(w) * h);
  glGetTextureImage(tex_, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, GLsizei(ids.size() * 4), ids.data());
  check_gl("gl-shadowmap: camera pass");
  st_.readback_ms += ms_since(t0);
  // GL rows run bottom to top; the host's rows top to bottom.
  const uint32_t ntri = g_.triangle_count();
  for (uint32_t y = 0; y < h; ++y) {
    const uint32_t* row = &ids[size_t(h - 1 - y) * w];
    for (uint32_t x = 0; x < w; ++x) {
      const size_t o = size_t(y) * w + x;
      const uint32_t id = row[x];
      if (id == 0 || id > ntri) {
        object_ids[o] = triangle_ids[o] = UINT32_MAX;
      } else {
        object_ids[o] = g_.tri_object[id - 1];
        triangle_ids[o] = g_.tri_prim[id - 1];
      }
    }
  }
  ++st_.frames;
  st_.pixels += uint64_t(w) * h;
}

}  // namespace lmm::gl

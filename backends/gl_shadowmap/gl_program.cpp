// GLSL program helpers (see gl_program.h).
#include "backends/gl_shadowmap/gl_program.h"

#include <cstdio>
#include <stdexcept>
#include <vector>

namespace lmm::gl {

namespace {

GLuint compile(const char* what, GLenum type, const std::string& src) {
  GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint n = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &n);
    std::vector<char> log(size_t(n) + 1, 0);
    glGetShaderInfoLog(s, n, nullptr, log.data());
    glDeleteShader(s);
    throw std::runtime_error(std::string(what) + ": shader does not compile: " + log.data());
  }
  return s;
}

GLuint link(const char* what, GLuint p) {
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint n = 0;
    glGetProgramiv(p, GL_INFO_LOG_LENGTH, &n);
    std::vector<char> log(size_t(n) + 1, 0);
    glGetProgramInfoLog(p, n, nullptr, log.data());
    glDeleteProgram(p);
    throw std::runtime_error(std::string(what) + ": program does not link: " + log.data());
  }
  return p;
}

}  // namespace

GLuint make_program(const char* what, const std::string& vertex, const std::string& fragment) {
  GLuint vs = compile(what, GL_VERTEX_SHADER, vertex);
  GLuint fs = compile(what, GL_FRAGMENT_SHADER, fragment);
  GLuint p = glCreateProgram();
  glAttachShader(p, vs);
  glAttachShader(p, fs);
  link(what, p);
  glDeleteShader(vs);
  glDeleteShader(fs);
  return p;
}

GLuint make_compute_program(const char* what, const std::string& compute) {
  GLuint cs = compile(what, GL_COMPUTE_SHADER, compute);
  GLuint p = glCreateProgram();
  glAttachShader(p, cs);
  link(what, p);
  glDeleteShader(cs);
  return p;
}

double GpuTimer::end_ms() {
  glQueryCounter(q_[1], GL_TIMESTAMP);
  GLuint64 a = 0, b = 0;
  glGetQueryObjectui64v(q_[0], GL_QUERY_RESULT, &a);
  glGetQueryObjectui64v(q_[1], GL_QUERY_RESULT, &b);
  return b >= a ? double(b - a) * 1e-6 : 0.0;
}

void check_gl(const char* where) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  char b[128];
  std::snprintf(b, sizeof b, "%s: OpenGL error 0x%04x", where, unsigned(e));
  while (glGetError() != GL_NO_ERROR) {
  }
  throw std::runtime_error(b);
}

}  // namespace lmm::gl

// Compiling and linking GLSL programs; GL errors as exceptions with the log.
#pragma once
#include <epoxy/gl.h>

#include <string>

namespace lmm::gl {

// A linked program from vertex + fragment source, or from compute source alone
// (fragment empty). Throws std::runtime_error with the compiler's log.
GLuint make_program(const char* what, const std::string& vertex, const std::string& fragment);
GLuint make_compute_program(const char* what, const std::string& compute);

// GPU time of a pass from two GL_TIMESTAMP queries (glQueryCounter) around
// it. Mesa 22.3's llvmpipe answers some GL_TIME_ELAPSED queries from time 0
// (measured: the first one in a context, and render passes after a compute
// dispatch, report the machine's uptime), so timestamps are used instead.
class GpuTimer {
 public:
  GpuTimer() { glGenQueries(2, q_); }
  ~GpuTimer() { glDeleteQueries(2, q_); }
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;
  void begin() { glQueryCounter(q_[0], GL_TIMESTAMP); }
  double end_ms();  // waits for the result

 private:
  GLuint q_[2] = {0, 0};
};

// Throws if glGetError reports an error, naming `where`.
void check_gl(const char* where);

}  // namespace lmm::gl

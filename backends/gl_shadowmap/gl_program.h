// Compiling and linking GLSL programs; GL errors as exceptions with the log.
#pragma once
#include <epoxy/gl.h>

#include <string>

namespace lmm::gl {

// A linked program from vertex + fragment source, or from compute source alone
// (fragment empty). Throws std::runtime_error with the compiler's log.
GLuint make_program(const char* what, const std::string& vertex, const std::string& fragment);
GLuint make_compute_program(const char* what, const std::string& compute);

// GPU time of a pass by a GL_TIME_ELAPSED query. Mesa 22.3's llvmpipe
// reports its first such query in a context from time 0 (measured: the
// machine's uptime), so the constructor runs and discards one.
class GpuTimer {
 public:
  GpuTimer();
  ~GpuTimer();
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;
  void begin() { glBeginQuery(GL_TIME_ELAPSED, q_); }
  double end_ms();  // ends the query and waits for its result

 private:
  GLuint q_ = 0;
};

// Throws if glGetError reports an error, naming `where`.
void check_gl(const char* where);

}  // namespace lmm::gl

// Compiling and linking GLSL programs; GL errors as exceptions with the log.
#pragma once
#include <epoxy/gl.h>

#include <string>

namespace lmm::gl {

// A linked program from vertex + fragment source, or from compute source alone
// (fragment empty). Throws std::runtime_error with the compiler's log.
GLuint make_program(const char* what, const std::string& vertex, const std::string& fragment);
GLuint make_compute_program(const char* what, const std::string& compute);

// Throws if glGetError reports an error, naming `where`.
void check_gl(const char* where);

}  // namespace lmm::gl

// Errors a user can act on. The message is complete: it names the file, the
// JSON path or line, what is wrong, and where useful what to do. Callers print
// it as it is and exit with a non-zero code.
#pragma once
#include <stdexcept>
#include <string>

namespace lmm {

// Bad input: a scene file, a mesh file, a command-line value.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A failure to read or write a file that is not the input's fault (disk full,
// permissions, a missing directory).
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lmm

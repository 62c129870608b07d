// Headless OpenGL 4.5 core through EGL, no window and no X server.
//
// The display is chosen once per process: the EGL device platform first
// (EGL_EXT_device_enumeration + eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT)),
// hardware devices before Mesa's software device, then Mesa's surfaceless
// platform (EGL_PLATFORM_SURFACELESS_MESA, llvmpipe on a machine without a GPU).
// Rendering goes to FBOs; contexts are made current with EGL_NO_SURFACE
// (EGL_KHR_surfaceless_context). GL and EGL functions come from libepoxy.
#pragma once
#include <epoxy/egl.h>

#include <string>

namespace lmm::gl {

// The process-wide display, initialised on first use. Never terminated: the
// module is never unloaded and contexts may outlive any one caller.
struct EglDisplayInfo {
  bool ok = false;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLConfig config = nullptr;
  std::string platform;  // "device" or "surfaceless"
  std::string error;     // why no display could be used (when !ok)
};
const EglDisplayInfo& egl_display();

// One GL 4.5 core context. Not current on any thread between calls: the host
// may call the module from different threads, one at a time, so every entry
// point makes it current for its duration (Current below) and releases it.
class EglContext {
 public:
  EglContext();  // throws std::runtime_error saying why
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;
  EGLContext handle() const { return ctx_; }

  class Current {
   public:
    explicit Current(const EglContext& c);
    ~Current();
  };

 private:
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

// What the probe found: "OpenGL <GL_VERSION> on <GL_RENDERER> (EGL <platform>)",
// or why it cannot run. Computed once per process.
bool gl_probe(std::string* message);

// The EGL error code as a name, e.g. "EGL_BAD_MATCH".
std::string egl_error_name(EGLint e);

}  // namespace lmm::gl

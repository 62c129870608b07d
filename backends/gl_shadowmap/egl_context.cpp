// Headless EGL display and GL 4.5 core contexts (see egl_context.h).
#include "backends/gl_shadowmap/egl_context.h"

#include <dlfcn.h>
#include <epoxy/gl.h>

#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace lmm::gl {

std::string egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS:
      return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED:
      return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS:
      return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC:
      return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE:
      return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG:
      return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT:
      return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY:
      return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH:
      return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER:
      return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE:
      return "EGL_BAD_SURFACE";
    default: {
      char b[32];
      std::snprintf(b, sizeof b, "EGL error 0x%04x", unsigned(e));
      return b;
    }
  }
}

namespace {

bool has_ext(const char* list, const char* name) {
  if (!list) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)); p += n)
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0)) return true;
  return false;
}

const EGLint kConfigAttribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                 EGL_OPENGL_BIT, EGL_NONE};
const EGLint kContextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                  4,
                                  EGL_CONTEXT_MINOR_VERSION,
                                  5,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                  EGL_NONE};

// Initialises dpy and checks that a GL 4.5 core context can be made on it.
// On failure says why in *why and leaves dpy terminated.
bool try_display(EGLDisplay dpy, EglDisplayInfo* out, std::string* why) {
  if (dpy == EGL_NO_DISPLAY) {
    *why = "no display (" + egl_error_name(eglGetError()) + ")";
    return false;
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(dpy, &major, &minor)) {
    *why = "eglInitialize failed (" + egl_error_name(eglGetError()) + ")";
    return false;
  }
  const char* ext = eglQueryString(dpy, EGL_EXTENSIONS);
  if (!has_ext(ext, "EGL_KHR_surfaceless_context")) {
    *why = "no EGL_KHR_surfaceless_context";
    eglTerminate(dpy);
    return false;
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    *why = "eglBindAPI(EGL_OPENGL_API) failed: desktop OpenGL is not offered";
    eglTerminate(dpy);
    return false;
  }
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(dpy, kConfigAttribs, &cfg, 1, &n) || n < 1) {
    *why = "no EGL config with EGL_OPENGL_BIT";
    eglTerminate(dpy);
    return false;
  }
  EGLContext c = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, kContextAttribs);
  if (c == EGL_NO_CONTEXT) {
    *why = "no OpenGL 4.5 core context (" + egl_error_name(eglGetError()) + ")";
    eglTerminate(dpy);
    return false;
  }
  eglDestroyContext(dpy, c);
  out->display = dpy, out->config = cfg, out->ok = true;
  return true;
}

EglDisplayInfo open_display() {
  EglDisplayInfo info;
  // libepoxy aborts the process when it cannot dlopen libEGL: look first.
  if (!::dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL)) {
    info.error = "libEGL.so.1 cannot be loaded (" + std::string(::dlerror()) +
                 "); install the EGL loader (Debian: libegl1) and a driver (libegl-mesa0)";
    return info;
  }
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  std::string tried;
  if (has_ext(client, "EGL_EXT_device_enumeration") && has_ext(client, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devs[16];
    EGLint n = 0;
    if (!eglQueryDevicesEXT(16, devs, &n) || n == 0) {
      tried += "device platform: no EGL devices; ";
    } else {
      // Hardware devices first; Mesa's software device only if no GPU works.
      for (int pass = 0; pass < 2 && !info.ok; ++pass)
        for (EGLint i = 0; i < n && !info.ok; ++i) {
          const char* dext = eglQueryDeviceStringEXT(devs[i], EGL_EXTENSIONS);
          const bool software = has_ext(dext, "EGL_MESA_device_software");
          if (software != (pass == 1)) continue;
          std::string why;
          EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devs[i], nullptr);
          if (try_display(d, &info, &why))
            info.platform = software ? "device (Mesa software device)" : "device";
          else
            tried += "device " + std::to_string(i) + ": " + why + "; ";
        }
    }
  } else {
    tried += "device platform: EGL_EXT_device_enumeration not offered; ";
  }
  if (!info.ok && has_ext(client, "EGL_MESA_platform_surfaceless")) {
    std::string why;
    EGLDisplay d =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (try_display(d, &info, &why))
      info.platform = "surfaceless";
    else
      tried += "surfaceless platform: " + why + "; ";
  } else if (!info.ok) {
    tried += "surfaceless platform: EGL_MESA_platform_surfaceless not offered; ";
  }
  if (!info.ok) {
    if (!client || (!has_ext(client, "EGL_EXT_device_enumeration") &&
                    !has_ext(client, "EGL_MESA_platform_surfaceless")))
      tried += "no EGL driver was found (Debian: install libegl-mesa0 or the GPU's EGL driver; "
               "check __EGL_VENDOR_LIBRARY_FILENAMES and EGL_PLATFORM); ";
    if (tried.size() >= 2) tried.resize(tried.size() - 2);
    info.error = "no headless OpenGL 4.5 core context: " + tried;
  }
  return info;
}

}  // namespace

const EglDisplayInfo& egl_display() {
  static const EglDisplayInfo info = open_display();
  return info;
}

EglContext::EglContext() {
  const EglDisplayInfo& d = egl_display();
  if (!d.ok) throw std::runtime_error(d.error);
  eglBindAPI(EGL_OPENGL_API);
  ctx_ = eglCreateContext(d.display, d.config, EGL_NO_CONTEXT, kContextAttribs);
  if (ctx_ == EGL_NO_CONTEXT)
    throw std::runtime_error("eglCreateContext (OpenGL 4.5 core) failed: " +
                             egl_error_name(eglGetError()));
}

EglContext::~EglContext() {
  if (ctx_ != EGL_NO_CONTEXT) eglDestroyContext(egl_display().display, ctx_);
}

EglContext::Current::Current(const EglContext& c) {
  eglBindAPI(EGL_OPENGL_API);
  if (!eglMakeCurrent(egl_display().display, EGL_NO_SURFACE, EGL_NO_SURFACE, c.handle()))
    throw std::runtime_error("eglMakeCurrent failed: " + egl_error_name(eglGetError()));
}

EglContext::Current::~Current() {
  eglMakeCurrent(egl_display().display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  // Calls come from whichever host thread (TBB workers in the shade stage):
  // leave no per-thread EGL state behind, to be torn down at thread exit
  // while the process exits (seen: an intermittent double free at exit).
  eglReleaseThread();
}

bool gl_probe(std::string* message) {
  static std::once_flag once;
  static bool ok = false;
  static std::string msg;
  std::call_once(once, [] {
    const EglDisplayInfo& d = egl_display();
    if (!d.ok) {
      msg = d.error + ". Use --visibility embree (and --camera-depth embree) instead.";
      return;
    }
    try {
      EglContext c;
      EglContext::Current cur(c);
      const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
      const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
      msg = std::string("OpenGL ") + (v ? v : "?") + " on " + (r ? r : "?") + " (EGL " +
            d.platform + ")";
      ok = true;
    } catch (const std::exception& e) {
      msg = std::string(e.what()) + ". Use --visibility embree instead.";
    }
  });
  *message = msg;
  return ok;
}

}  // namespace lmm::gl

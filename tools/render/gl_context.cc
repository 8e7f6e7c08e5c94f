#include "tools/render/gl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>

#include "common/error.h"

namespace ddpgfd::render {

namespace {

std::string EglError(const char* what) {
  char line[400];
  std::snprintf(line, sizeof(line),
                "render: no OpenGL context: %s failed (EGL error 0x%04x; Mesa's EGL, libegl-mesa0 and "
                "libgl1-mesa-dri, provides the surfaceless platform: scripts/setup installs them)",
                what, static_cast<unsigned>(eglGetError()));
  return line;
}

// glGetString without GL headers (MuJoCo loads GL itself).
constexpr unsigned kGlRenderer = 0x1F01, kGlVersion = 0x1F02;
using GetStringFn = const unsigned char* (*)(unsigned);

}  // namespace

GlContext::GlContext() {
  const auto get_platform_display =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) {
    throw StartupError("render: no OpenGL context: EGL has no eglGetPlatformDisplayEXT (is Mesa's libegl-mesa0 installed?)");
  }
  EGLDisplay display = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) throw StartupError(EglError("eglGetPlatformDisplayEXT(surfaceless)"));
  EGLint major = 0, minor = 0;
  if (eglInitialize(display, &major, &minor) != EGL_TRUE) throw StartupError(EglError("eglInitialize(surfaceless)"));
  display_ = display;
  const EGLint attributes[] = {EGL_RED_SIZE,          8,
                               EGL_GREEN_SIZE,        8,
                               EGL_BLUE_SIZE,         8,
                               EGL_ALPHA_SIZE,        8,
                               EGL_DEPTH_SIZE,        24,
                               EGL_STENCIL_SIZE,      8,
                               EGL_COLOR_BUFFER_TYPE, EGL_RGB_BUFFER,
                               EGL_SURFACE_TYPE,      EGL_PBUFFER_BIT,
                               EGL_RENDERABLE_TYPE,   EGL_OPENGL_BIT,
                               EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (eglChooseConfig(display, attributes, &config, 1, &configs) != EGL_TRUE || configs < 1) {
    eglTerminate(display);
    throw StartupError(EglError("eglChooseConfig(RGBA8, depth 24, desktop OpenGL)"));
  }
  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    eglTerminate(display);
    throw StartupError(EglError("eglBindAPI(EGL_OPENGL_API)"));
  }
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) {
    eglTerminate(display);
    throw StartupError(EglError("eglCreateContext"));
  }
  context_ = context;
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) != EGL_TRUE) {
    const std::string message = EglError("eglMakeCurrent(no surface)");
    eglDestroyContext(display, context);
    eglTerminate(display);
    throw StartupError(message);
  }
  const auto get_string = reinterpret_cast<GetStringFn>(eglGetProcAddress("glGetString"));
  const unsigned char* renderer = get_string != nullptr ? get_string(kGlRenderer) : nullptr;
  const unsigned char* version = get_string != nullptr ? get_string(kGlVersion) : nullptr;
  if (renderer == nullptr || version == nullptr) {
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, context);
    eglTerminate(display);
    throw StartupError("render: no OpenGL context: the EGL context answers no glGetString");
  }
  description_ = std::string(reinterpret_cast<const char*>(renderer)) + ", " + reinterpret_cast<const char*>(version);
}

GlContext::~GlContext() {
  eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(display_, context_);
  eglTerminate(display_);
}

}  // namespace ddpgfd::render

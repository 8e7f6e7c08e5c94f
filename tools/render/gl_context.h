#pragma once

#include <string>

namespace ddpgfd::render {

// A headless OpenGL context for MuJoCo's renderer: EGL on Mesa's surfaceless
// platform (EGL_MESA_platform_surfaceless), so no X server or display is
// needed; Mesa renders on the GPU's render node when there is one, else on
// the CPU (llvmpipe). No window surface: MuJoCo draws into its own offscreen
// framebuffer (mjFB_OFFSCREEN). Debian's libmujoco 2.2.2 links no GL library
// and finds GL's functions at run time (glX, EGL or OSMesa GetProcAddress,
// whichever the process provides): this program links libEGL.
//
// Current on the constructing thread until destroyed. Throws StartupError
// with one line naming what failed (no EGL vendor, no surfaceless platform,
// no desktop-GL config, no context).
class GlContext {
 public:
  GlContext();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // GL_RENDERER and GL_VERSION of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Compatibility Profile) Mesa 22.3.6".
  const std::string& description() const { return description_; }

 private:
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string description_;
};

}  // namespace ddpgfd::render

#include "tools/render/scene_renderer.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/error.h"

namespace ddpgfd::render {

namespace {

// mju_error's handler while the GL context is made: MuJoCo cannot go on
// from its own errors, and a throw through its C frames is not allowed.
void GlSetupError(const char* message) {
  std::fprintf(stderr, "ddpgfd render: MuJoCo cannot render with this OpenGL context: %s\n", message);
  std::fflush(stderr);
  std::_Exit(2);
}

}  // namespace

SceneRenderer::SceneRenderer(const mjModel* model, int width, int height)
    : width_(width), height_(height), context_model_(mj_copyModel(nullptr, model)) {
  if (!context_model_) throw StartupError("render: could not copy the model");
  context_model_->vis.global.offwidth = width;
  context_model_->vis.global.offheight = height;
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjv_defaultFreeCamera(context_model_.get(), &camera_);
  mjr_defaultContext(&context_);
  mjv_makeScene(context_model_.get(), &scene_, 2000);
  void (*previous)(const char*) = mju_user_error;
  mju_user_error = GlSetupError;
  mjr_makeContext(context_model_.get(), &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mju_user_error = previous;
  if (context_.currentBuffer != mjFB_OFFSCREEN || context_.offWidth < width || context_.offHeight < height) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw StartupError("render: MuJoCo's offscreen buffer is " + std::to_string(context_.offWidth) + "x" +
                       std::to_string(context_.offHeight) + ", not the " + std::to_string(width) + "x" +
                       std::to_string(height) + " asked for");
  }
  flipped_.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
}

SceneRenderer::~SceneRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

void SceneRenderer::SetCamera(const CameraPose& pose) {
  camera_.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) camera_.lookat[i] = pose.lookat[static_cast<size_t>(i)];
  camera_.distance = pose.distance;
  camera_.azimuth = pose.azimuth;
  camera_.elevation = pose.elevation;
}

void SceneRenderer::Render(const mjModel* model, mjData* data, RgbImage& image) {
  mjv_updateScene(model, data, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport{0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(flipped_.data(), nullptr, viewport, &context_);
  image.width = width_;
  image.height = height_;
  image.pixels.resize(flipped_.size());
  const size_t stride = static_cast<size_t>(width_) * 3;
  for (int y = 0; y < height_; ++y) {
    std::memcpy(image.pixels.data() + static_cast<size_t>(y) * stride,
                flipped_.data() + static_cast<size_t>(height_ - 1 - y) * stride, stride);
  }
}

}  // namespace ddpgfd::render

#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <vector>

#include "sim/mujoco_model.h"
#include "tools/render/image_files.h"

namespace ddpgfd::render {

// A fixed free camera: MuJoCo's lookat / distance / azimuth / elevation.
struct CameraPose {
  std::array<double, 3> lookat{0.35, 0.05, 0.2};  // m, world
  double distance = 1.45;                         // m
  double azimuth = 125;                           // degrees
  double elevation = -18;                         // degrees
};

// MuJoCo's own renderer (mjv_updateScene + mjr_render) into its offscreen
// framebuffer of width x height, read back as RGB. Needs a current OpenGL
// context (GlContext). `model` is the one the frames will show: its meshes
// and textures are uploaded once; the offscreen buffer is sized on a copy, so
// the simulation's model is not touched. MuJoCo ends the process on a GL
// failure of its own (mju_error): while the context is made, that is one line
// and exit 2.
class SceneRenderer {
 public:
  SceneRenderer(const mjModel* model, int width, int height);  // throws StartupError
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  void SetCamera(const CameraPose& pose);
  // The scene of (model, data) as it is now; `data` is not changed in any
  // way the simulation sees (mjv_updateScene only reads it).
  void Render(const mjModel* model, mjData* data, RgbImage& image);

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  sim::ModelPtr context_model_;  // the copy the context was made from
  mjvScene scene_{};
  mjvOption option_{};
  mjvCamera camera_{};
  mjrContext context_{};
  std::vector<uint8_t> flipped_;  // OpenGL's rows, bottom to top
};

}  // namespace ddpgfd::render

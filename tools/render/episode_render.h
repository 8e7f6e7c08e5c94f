#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace ddpgfd::render {

// `ddpgfd render`: a policy file's noise-free episodes in simulation, drawn
// by MuJoCo's own renderer offscreen, as PNG frames and an animated GIF.
struct RenderOptions {
  std::string policy;  // a policy.nn of ddpgfd train
  std::string task = "peg";
  std::string out;     // directory: episode_NNN/frame_NNNN.png, episode_NNN.gif, render.json
  int32_t episodes = 1;
  int32_t width = 640, height = 480;
  // Frames per second of simulated time, sampled from the physics steps (2 ms);
  // 25 plays in real time (a GIF's delays are whole hundredths of a second).
  double fps = 25;
  // The episodes of `ddpgfd eval --seed S` (those of `ddpgfd train --seed S`'s
  // final evaluation): render episode k is eval's episode k.
  int64_t seed = 1;

  void Validate() const;  // throws StartupError naming the option
};

struct RenderedEpisode {
  uint64_t seed = 0;
  bool success = false;
  int32_t steps = 0;         // control steps
  int32_t frames = 0;        // PNG files, and GIF frames
  double sim_seconds = 0;    // simulated time the frames span
  std::string frames_dir;    // episode_NNN/ (frame_NNNN.png)
  std::string gif;           // episode_NNN.gif
};

struct RenderResult {
  std::vector<RenderedEpisode> episodes;
  double success_rate = 0;
  std::string gl;            // the OpenGL renderer that drew them
  int32_t gif_delay_cs = 0;  // per frame; the last frame of an episode is held 1 s
};

// Throws StartupError with one line naming the cause: an unknown task or one
// without a MuJoCo scene (slot), a missing or mismatched policy file, an
// output directory that cannot be written, no OpenGL context.
RenderResult RenderEpisodes(const RenderOptions& options);

nlohmann::json RenderResultJson(const RenderOptions& options, const RenderResult& result);

}  // namespace ddpgfd::render

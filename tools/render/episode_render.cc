#include "tools/render/episode_render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "common/error.h"
#include "core/policy.h"
#include "nn/mlp.h"
#include "sim/insertion_env.h"
#include "sim/insertion_task.h"
#include "tools/render/gl_context.h"
#include "tools/render/image_files.h"
#include "tools/render/scene_renderer.h"
#include "tools/train/train_outputs.h"

namespace ddpgfd::render {

namespace fs = std::filesystem;

namespace {

constexpr int kHoldLastFrameCs = 100;  // the inserted (or final) state stays up for a second

std::string Numbered(const char* pattern, int n) {
  char name[64];
  std::snprintf(name, sizeof(name), pattern, n);
  return name;
}

// The fixed view of one episode: a free camera aimed just above the socket
// and towards the arm's base, so the arm, the plug and the socket are all in
// the frame (the socket moves +-2 cm between episodes; the view follows it).
CameraPose ViewOfSocket(const sim::InsertionEnv::SocketPose& socket) {
  CameraPose pose;
  pose.lookat = {socket.pos[0] - 0.2, socket.pos[1] - 0.02, socket.pos[2] + 0.28};
  return pose;
}

// The evaluator's environment, drawn as it runs: every Reset starts an
// episode's frames, the physics observer takes one frame per 1/fps of
// simulated time, and the step that ends the episode closes its GIF. The
// episodes themselves are train::Evaluate's, unchanged.
class RecordingEnvironment final : public sim::Environment {
 public:
  RecordingEnvironment(sim::InsertionEnv& env, SceneRenderer& renderer, const RenderOptions& options, RenderResult& result)
      : env_(env), renderer_(renderer), options_(options), result_(result) {
    const double dt = env.model()->opt.timestep;
    frame_period_ = std::max(dt, 1.0 / options.fps);
    tolerance_ = 0.5 * dt;
    delay_cs_ = std::max(2, static_cast<int>(std::lround(100.0 / options.fps)));
    result_.gif_delay_cs = delay_cs_;
    env_.SetPhysicsObserver([this] { OnPhysicsStep(); });
  }
  ~RecordingEnvironment() override { env_.SetPhysicsObserver({}); }
  RecordingEnvironment(const RecordingEnvironment&) = delete;
  RecordingEnvironment& operator=(const RecordingEnvironment&) = delete;

  [[nodiscard]] std::string name() const override { return env_.name(); }
  [[nodiscard]] int obs_dim() const override { return env_.obs_dim(); }
  [[nodiscard]] int act_dim() const override { return env_.act_dim(); }
  [[nodiscard]] int max_steps() const override { return env_.max_steps(); }

  std::vector<float> Reset(uint64_t seed) override {
    if (gif_) FinishEpisode();
    std::vector<float> obs = env_.Reset(seed);
    RenderedEpisode e;
    e.seed = seed;
    const int index = static_cast<int>(result_.episodes.size());
    e.frames_dir = (fs::path(options_.out) / Numbered("episode_%03d", index)).string();
    e.gif = e.frames_dir + ".gif";
    fs::create_directories(e.frames_dir);
    result_.episodes.push_back(e);
    renderer_.SetCamera(ViewOfSocket(env_.socket_pose()));
    gif_ = std::make_unique<GifWriter>(e.gif, options_.width, options_.height);
    pending_.reset();
    start_time_ = env_.data()->time;
    next_frame_time_ = start_time_;
    Capture();
    return obs;
  }

  sim::StepResult Step(const std::vector<float>& action) override {
    sim::StepResult r = env_.Step(action);
    RenderedEpisode& e = result_.episodes.back();
    ++e.steps;
    if (r.terminated || r.truncated) {
      e.success = r.success;
      // The state the episode ended in, unless the last frame already shows it.
      if (env_.data()->time > last_frame_time_ + tolerance_) Capture();
      FinishEpisode();
    }
    return r;
  }

  void FinishEpisode() {
    if (!gif_) return;
    if (pending_) gif_->AddFrame(*pending_, kHoldLastFrameCs);
    pending_.reset();
    gif_->Close();
    gif_.reset();
  }

 private:
  void OnPhysicsStep() {
    if (gif_ && env_.data()->time + tolerance_ >= next_frame_time_) Capture();
  }

  // Renders the scene now: a PNG at once, into the GIF one frame behind (the
  // last one of an episode is held longer).
  void Capture() {
    RenderedEpisode& e = result_.episodes.back();
    renderer_.Render(env_.model(), env_.mutable_data(), image_);
    WritePng((fs::path(e.frames_dir) / Numbered("frame_%04d.png", e.frames)).string(), image_);
    if (pending_) {
      gif_->AddFrame(*pending_, delay_cs_);
    } else {
      pending_.emplace();
    }
    std::swap(*pending_, image_);
    ++e.frames;
    last_frame_time_ = env_.data()->time;
    e.sim_seconds = last_frame_time_ - start_time_;
    next_frame_time_ += frame_period_;
  }

  sim::InsertionEnv& env_;
  SceneRenderer& renderer_;
  const RenderOptions& options_;
  RenderResult& result_;
  double frame_period_ = 0, tolerance_ = 0;
  int delay_cs_ = 4;
  std::unique_ptr<GifWriter> gif_;
  std::optional<RgbImage> pending_;
  RgbImage image_;
  double start_time_ = 0, next_frame_time_ = 0, last_frame_time_ = 0;
};

}  // namespace

void RenderOptions::Validate() const {
  if (policy.empty()) throw StartupError("--policy: a policy file is required");
  std::error_code ec;
  if (!fs::is_regular_file(policy, ec)) throw StartupError("--policy: " + policy + " is not a file");
  if (out.empty()) throw StartupError("--out: an output directory is required");
  if (episodes < 1 || episodes > 1000) throw StartupError("--episodes: must be in [1, 1000]");
  if (width < 16 || width > 4096 || height < 16 || height > 4096) {
    throw StartupError("--width/--height: must be in [16, 4096] pixels");
  }
  if (!(fps > 0 && fps <= 500)) throw StartupError("--fps: must be in (0, 500]");
  if (seed < 0) throw StartupError("--seed: must be >= 0");
}

RenderResult RenderEpisodes(const RenderOptions& options) {
  options.Validate();
  if (options.task == "slot") throw StartupError("--task slot: the built-in slot task has no MuJoCo scene to render");
  const sim::InsertionTaskSpec& spec = sim::GetInsertionTask(options.task);  // throws naming --task
  sim::InsertionEnv env(spec);
  const core::Policy policy = core::LoadPolicyFile(options.policy, env.obs_dim(), env.act_dim());
  RenderResult result;
  const GlContext gl;  // before anything is written: no context, no output
  result.gl = gl.description();
  SceneRenderer renderer(env.model(), options.width, options.height);
  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec || !fs::is_directory(options.out)) throw StartupError("--out: cannot create the directory " + options.out);
  nn::MlpWorkspace ws;
  const train::ActFn act = [&](const std::vector<float>& obs, std::vector<float>& action) { policy.Act(obs, action, ws); };
  train::TrainConfig c;
  c.task = options.task;
  {
    RecordingEnvironment recording(env, renderer, options, result);
    const train::CurvePoint p =
        train::Evaluate(c, act, recording, options.episodes, train::FinalEvaluationSeed(options.seed));
    recording.FinishEpisode();
    result.success_rate = p.success_rate;
  }
  std::ofstream(fs::path(options.out) / "render.json") << RenderResultJson(options, result).dump(2) << '\n';
  return result;
}

nlohmann::json RenderResultJson(const RenderOptions& options, const RenderResult& result) {
  nlohmann::json episodes = nlohmann::json::array();
  for (const RenderedEpisode& e : result.episodes) {
    episodes.push_back({{"seed", e.seed},
                        {"success", e.success},
                        {"steps", e.steps},
                        {"frames", e.frames},
                        {"sim_seconds", e.sim_seconds},
                        {"frames_dir", e.frames_dir},
                        {"gif", e.gif}});
  }
  return {{"policy", options.policy}, {"task", options.task},         {"seed", options.seed},
          {"width", options.width},   {"height", options.height},     {"fps", options.fps},
          {"gif_delay_cs", result.gif_delay_cs}, {"success_rate", result.success_rate}, {"gl", result.gl},
          {"episodes", episodes}};
}

}  // namespace ddpgfd::render
